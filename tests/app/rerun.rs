//! The app's "Stream to Rerun": an autopilot run of the app model streamed to a real
//! `rerun --serve-grpc` (Rerun 0.36.3 CLI, installed by scripts/test.sh) holds one error sample
//! per tracker tick and one s sample per controller tick; an unreachable viewer is an error
//! message, not a panic.
#![cfg(feature = "gui")]

use crate::rerun_cli::{Recording, RerunServer, verify};
use needlesteer::app::model::{AppModel, ModelConfig, OperatorControls};
use needlesteer::app::record::rerun_stream::{RerunStream, StreamTarget};
use needlesteer::rerun_sink::entities as e;
use needlesteer::scenario;

fn model() -> AppModel {
    model_of("paper-set1", 1.0)
}

/// The app on bundled scenario `spec` at `time_scale`, the autopilot on.
fn model_of(spec: &str, time_scale: f64) -> AppModel {
    let mut m = AppModel::new(
        scenario::load(spec).expect("bundled scenario"),
        ModelConfig {
            recordings_dir: None,
            seed: 5,
            time_scale,
        },
    );
    m.teleop.autopilot = true;
    m
}

#[test]
fn an_autopilot_run_streams_every_tick_to_a_rerun_server() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let got = tmp.path().join("got.rrd");
    let mut server = RerunServer::start(&got, &tmp.path().join("server.log"));
    let mut m = model();
    // The model owns the stream: each frame's advance logs what the frame did.
    m.toggle_rerun(&StreamTarget::Connect(server.url()));
    assert!(m.rerun().stream.is_some(), "{:?}", m.rerun().error);
    let mut frames = 0;
    while !m.shown().is_finished() && frames < 5_000 {
        m.advance(0.1, &OperatorControls::default());
        assert!(m.rerun().error.is_none(), "{:?}", m.rerun().error);
        frames += 1;
    }
    assert!(m.shown().is_finished());
    let ticks = m.shown().views().plots.ticks;
    let surface_ticks = m.shown().views().plots.surface_ticks;
    assert!(ticks > 1000, "{ticks} ticks");
    m.toggle_rerun(&StreamTarget::Spawn);
    assert!(
        m.rerun().stream.is_none(),
        "the second toggle stops (and flushes) the stream"
    );
    server.stop();
    verify(&got, false);
    let rec = Recording::read(&got);
    assert_eq!(
        rec.rows(e::PLOT_ERROR_TRUE),
        ticks,
        "one error sample per tick"
    );
    assert_eq!(
        rec.rows(e::PLOT_SURFACE),
        surface_ticks,
        "one s per controller tick"
    );
    assert!(rec.rows(e::NEEDLE_PATH) > 0, "the needle path is streamed");
    assert!(
        rec.event_lines.iter().any(|l| l.contains("flip #1")),
        "the flips are in the event log: {:?}",
        rec.event_lines
    );
}

#[test]
fn an_unreachable_viewer_is_a_clear_error() {
    let mut m = model();
    let port = crate::rerun_cli::free_port();
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let target = StreamTarget::Connect(url.clone());
    let err = RerunStream::start(&target, m.live_loaded(), m.live_scene(), m.trial())
        .err()
        .expect("no viewer listens there");
    // Through the model, as the panel does: no stream, the reason kept for the panel.
    m.toggle_rerun(&StreamTarget::Connect(url.clone()));
    assert!(m.rerun().stream.is_none());
    assert_eq!(m.rerun().error.as_deref(), Some(err.as_str()));
    assert!(err.contains(&url) || err.contains("viewer"), "{err}");
    // The app model is unaffected and keeps running.
    m.advance(1.0, &OperatorControls::default());
    assert!(m.snapshot().tip.position.z > 0.0);
}

#[test]
fn the_app_linked_to_the_rig_streams_what_was_measured() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let got = tmp.path().join("got.rrd");
    let mut server = RerunServer::start(&got, &tmp.path().join("server.log"));
    let (mut m, rig) = super::model::linked_model_with(
        None,
        None,
        needlesteer::link::rig::RigOptions {
            port: 0,
            ..Default::default()
        },
    );
    m.toggle_rerun(&StreamTarget::Connect(server.url()));
    assert!(m.rerun().stream.is_some(), "{:?}", m.rerun().error);
    // Hold insert for a few seconds of the rig's wall clock.
    super::model::wall_frames(&mut m, super::model::HOLD, 4.0, |_| false);
    let depth = m.snapshot().depth;
    assert!(depth > 5.0, "the linked needle went in: {depth} mm");
    assert!(m.rerun().error.is_none(), "{:?}", m.rerun().error);
    m.toggle_rerun(&StreamTarget::Spawn);
    m.disconnect_link();
    drop(rig);
    server.stop();
    verify(&got, false);
    let rec = Recording::read(&got);
    // The tracked tip moves in the stream (not the idle simulated needle at the entry point),
    // with measured errors and no truth.
    assert!(rec.rows(e::NEEDLE_TIP) > 5, "{:?}", rec.rows);
    assert!(rec.rows(e::PLOT_ERROR_MEASURED) > 20, "{:?}", rec.rows);
    assert_eq!(rec.rows(e::PLOT_ERROR_TRUE), 0, "{:?}", rec.rows);
}

#[test]
fn an_edit_of_the_world_is_streamed_the_placed_sphere_logged_and_the_event_too() {
    use needlesteer::scenario::WorldEdit;
    let tmp = tempfile::tempdir().expect("tempdir");
    let got = tmp.path().join("got.rrd");
    let mut server = RerunServer::start(&got, &tmp.path().join("server.log"));
    let mut m = model_of("avoid-obstacles", 4.0);
    m.toggle_rerun(&StreamTarget::Connect(server.url()));
    assert!(m.rerun().stream.is_some(), "{:?}", m.rerun().error);
    for _ in 0..20 {
        m.advance(0.1, &OperatorControls::default());
    }
    assert!(m.edit_world(WorldEdit::AddSphere {
        center: [0.0, 5.0, 40.0],
        radius: 1.0,
        margin: 0.5,
    }));
    for _ in 0..20 {
        m.advance(0.1, &OperatorControls::default());
    }
    assert!(m.rerun().error.is_none(), "{:?}", m.rerun().error);
    m.toggle_rerun(&StreamTarget::Spawn);
    server.stop();
    verify(&got, false);
    let rec = Recording::read(&got);
    let placed = format!("{}/placed_1", e::WORLD_OBSTACLES);
    assert!(
        rec.rows(&placed) >= 1,
        "{:?}",
        rec.rows.keys().collect::<Vec<_>>()
    );
    assert!(
        rec.event_lines
            .iter()
            .any(|l| l.contains("edited: a sphere")),
        "{:?}",
        rec.event_lines
    );
}

#[test]
fn an_exercise_attempts_ghost_is_streamed_once_it_is_scored() {
    use needlesteer::app::teaching::TeachingOptions;
    let tmp = tempfile::tempdir().expect("tempdir");
    let got = tmp.path().join("got.rrd");
    let mut server = RerunServer::start(&got, &tmp.path().join("server.log"));
    let mut m = model_of("paper-set1", 20.0);
    let opts = TeachingOptions {
        trainee: Some("ada".into()),
        exercise: Some("manual".into()),
        db: Some(tmp.path().join("history.sqlite")),
        exercises: Some(tmp.path().join("no-such-folder")),
    };
    // A manual-mode trainee who holds the insert key and never flips: the ghost flips and
    // lands elsewhere.
    assert!(m.set_teaching(&opts, false), "{:?}", m.notice);
    m.toggle_rerun(&StreamTarget::Connect(server.url()));
    assert!(m.rerun().stream.is_some(), "{:?}", m.rerun().error);
    for _ in 0..400 {
        m.advance(0.1, &crate::model::HOLD);
        if m.teaching.result.is_some() {
            break;
        }
    }
    assert!(m.teaching.result.is_some(), "the attempt never ended");
    m.advance(0.1, &crate::model::HOLD);
    assert!(m.rerun().error.is_none(), "{:?}", m.rerun().error);
    m.toggle_rerun(&StreamTarget::Spawn);
    server.stop();
    verify(&got, false);
    let rec = Recording::read(&got);
    for entity in [e::WORLD_GHOST, e::SIDE_GHOST, e::TOP_GHOST] {
        assert_eq!(
            rec.rows(entity),
            1,
            "{entity}: {:?}",
            rec.rows.keys().collect::<Vec<_>>()
        );
    }
}
