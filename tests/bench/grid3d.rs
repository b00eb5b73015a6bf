//! `bench --sets 3d`: the grid's sets, its table and its figure.

use needlesteer::bench::grid3d::{self, CONTROLLERS, DEFLECTIONS, LATERALS};
use needlesteer::bench::run_sets;

#[test]
fn the_3d_grid_runs_every_cell_for_every_controller_on_the_same_trials_and_draws_its_figure() {
    let sets = grid3d::grid_3d_sets().expect("every cell is a valid scenario");
    assert_eq!(
        sets.len(),
        2 * LATERALS.len() * DEFLECTIONS.len() * CONTROLLERS.len()
    );
    let report = run_sets(&sets, 3, Some(11), |_| {});
    let table = grid3d::markdown(&report, &sets);
    assert_eq!(table.lines().count(), 2 + sets.len());
    // k0 guarantees nothing 10 mm off the plane, everything in it.
    assert!(
        table.contains("| set 1 | 10 | 0 | not guaranteed (-2.8 mm) | sliding3d |"),
        "{table}"
    );
    assert!(
        table.contains("| set 1 | 0 | 0 | reachable (+7.2 mm) | spin3d |"),
        "{table}"
    );
    // The same trials for every controller of a cell: the planar law's y error in the plane
    // does not depend on x_d (it does not see x), so its rows agree across offsets.
    let planar = |x: f64| {
        sets.iter()
            .zip(&report.sets)
            .find(|(s, _)| {
                s.id.starts_with("paper-set1-x")
                    && s.scenario.target.lateral == x
                    && s.scenario.target.deflection == 0.0
                    && s.id.ends_with("-sliding")
            })
            .map(|(_, r)| r.stats.target_mean_abs_error_mm)
            .expect("the cell")
    };
    assert_eq!(planar(0.0), planar(5.0));
    #[cfg(feature = "figures")]
    {
        let dir = tempfile::tempdir().unwrap();
        let png = needlesteer::bench::figures::grid3d_figure(dir.path(), &sets, &report)
            .expect("the figure");
        let bytes = std::fs::read(&png).unwrap();
        assert!(bytes.len() > 10_000 && bytes.starts_with(b"\x89PNG"));
    }
}
