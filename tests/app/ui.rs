//! The app's real UI (every panel, the key handling, the buttons) driven by `egui_kittest`
//! frame by frame, without a window or GPU: the harness's clock is the session's clock, so
//! each check is exact.
#![cfg(feature = "gui")]

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use needlesteer::app::AppOptions;
use needlesteer::app::gui::GuiApp;
use needlesteer::app::model::{AppModel, ModelConfig};
use needlesteer::scenario;
use needlesteer::session::{Authority, Event};

/// Seconds per harness step.
const DT: f32 = 0.05;

fn options() -> AppOptions {
    AppOptions {
        scenario: "paper-set1".into(),
        autopilot: false,
        authority: Authority::Automatic,
        exit_after: None,
        screenshot: None,
        fps_report: false,
        orbit_camera: false,
        repeat_insertions: false,
        sessions_dir: None,
        time_scale: 1.0,
        seed: 3,
        size: [1280.0, 800.0],
        link: Default::default(),
    }
}

fn harness(time_scale: f64) -> Harness<'static, GuiApp> {
    let opts = options();
    let model = AppModel::new(
        scenario::load(&opts.scenario).expect("bundled scenario"),
        ModelConfig {
            sessions_dir: None,
            seed: opts.seed,
            time_scale,
        },
    );
    let ctx = eframe::egui::Context::default();
    let app = GuiApp::headless(&ctx, model, &opts);
    let mut h = Harness::builder()
        .with_size([1280.0, 800.0])
        .with_step_dt(DT)
        .build_ui_state(|ui, app: &mut GuiApp| app.frame(ui, None), app);
    h.run_steps(2);
    h
}

fn depth(h: &Harness<'_, GuiApp>) -> f64 {
    h.state().model().shown().session.tip_position().z
}

#[test]
fn holding_up_inserts_at_the_set_speed_and_releasing_stops() {
    let mut h = harness(1.0);
    h.state_mut().model_mut().set_speed = 4.0;
    let z0 = depth(&h);
    h.key_down(eframe::egui::Key::ArrowUp);
    h.run_steps(40); // 2 s
    let z1 = depth(&h);
    // The first held frame may start a step late; the tip angle is a few mrad.
    assert!(
        (z1 - z0 - 8.0).abs() < 4.0 * 0.05 + 0.02,
        "2 s at 4 mm/s inserted {} mm",
        z1 - z0
    );
    h.key_up(eframe::egui::Key::ArrowUp);
    h.run_steps(20);
    let z2 = depth(&h);
    assert!(
        z2 - z1 < 4.0 * 0.05 + 1e-9,
        "released: the tip moved {} mm",
        z2 - z1
    );
    h.run_steps(20);
    assert_eq!(depth(&h), z2, "released: the depth must not change");
}

#[test]
fn the_autopilot_key_runs_an_insertion_with_flips_and_space_pauses_it() {
    // 20 simulated s per harness second: a 60 s insertion takes 60 steps.
    let mut h = harness(20.0);
    h.key_press(eframe::egui::Key::A);
    h.run_steps(10);
    assert!(h.state().model().autopilot);
    let z = depth(&h);
    assert!(z > 5.0, "autopilot: depth {z}");
    h.key_press(eframe::egui::Key::Space);
    h.run_steps(2);
    let paused = depth(&h);
    h.run_steps(10);
    assert_eq!(depth(&h), paused, "Space pauses the insertion");
    h.key_press(eframe::egui::Key::Space);
    h.run_steps(200);
    let run = h.state().model().shown();
    assert!(
        run.session.is_finished(),
        "the insertion ends at the target depth"
    );
    let flips = run
        .history
        .events
        .iter()
        .filter(|e| matches!(e, Event::FlipStarted { .. }))
        .count();
    assert!(flips >= 2, "{flips} flips in the event list");
    // The event list in the side panel shows them.
    assert!(h.query_by_label_contains("flip #1 done").is_some());
}

#[test]
fn advisory_mode_from_the_top_bar_waits_for_f() {
    let mut h = harness(20.0);
    h.get_by_label("advisory").click();
    h.run_steps(1);
    assert_eq!(h.state().model().authority(), Authority::Advisory);
    h.key_press(eframe::egui::Key::A);
    let mut advised = false;
    for _ in 0..400 {
        h.run_steps(1);
        if h.state().model().shown().session.advice().is_some() {
            advised = true;
            break;
        }
    }
    assert!(advised, "the controller never advised a flip");
    h.run_steps(2); // 2 simulated s
    let run = h.state().model().shown();
    assert!(
        run.session.advice().is_some(),
        "advice waits for the clinician"
    );
    assert_eq!(run.session.metrics().rotations, 0, "no flip without F");
    h.key_press(eframe::egui::Key::F);
    h.run_steps(2);
    let run = h.state().model().shown();
    assert_eq!(run.reaction_times.len(), 1, "F confirms the advice");
    assert!(run.reaction_times[0] >= 1.9, "{:?}", run.reaction_times);
}

#[test]
fn help_opens_with_f1_and_lists_the_keys() {
    let mut h = harness(1.0);
    assert!(h.query_by_label("Keys and controls").is_none());
    h.key_press(eframe::egui::Key::F1);
    h.run_steps(2);
    assert!(h.query_by_label("Keys and controls").is_some());
    assert!(
        h.query_by_label_contains("insert at the set speed")
            .is_some()
    );
}
