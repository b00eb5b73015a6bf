//! The app's real UI (every panel, the key handling, the buttons) driven by `egui_kittest`
//! frame by frame, without a window or GPU: the harness's clock is the session's clock, so
//! each check is exact.
#![cfg(feature = "gui")]

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use needlesteer::app::AppOptions;
use needlesteer::app::gui::GuiApp;
use needlesteer::app::model::{AppModel, ModelConfig};
use needlesteer::events::Event;
use needlesteer::scenario;
use needlesteer::steering::Authority;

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
        recordings_dir: None,
        time_scale: 1.0,
        seed: 3,
        size: [1280.0, 800.0],
        link: None,
        replay: None,
        teaching: Default::default(),
    }
}

fn harness(time_scale: f64) -> Harness<'static, GuiApp> {
    let opts = options();
    let model = AppModel::new(
        scenario::load(&opts.scenario).expect("bundled scenario"),
        ModelConfig {
            recordings_dir: None,
            seed: opts.seed,
            time_scale,
        },
    );
    let mut h = harness_of(model);
    h.run_steps(2);
    h
}

/// The real UI of `model` at 1280×800, stepped by [`DT`].
fn harness_of(model: AppModel) -> Harness<'static, GuiApp> {
    let opts = options();
    let ctx = eframe::egui::Context::default();
    let app = GuiApp::headless(&ctx, model, &opts);
    Harness::builder()
        .with_size([1280.0, 800.0])
        .with_step_dt(DT)
        .build_ui_state(|ui, app: &mut GuiApp| app.frame(ui, None), app)
}

fn depth(h: &Harness<'_, GuiApp>) -> f64 {
    h.state()
        .model()
        .shown()
        .session()
        .expect("a simulated run")
        .tip_position()
        .z
}

#[test]
fn holding_up_inserts_at_the_set_speed_and_releasing_stops() {
    let mut h = harness(1.0);
    h.state_mut().model_mut().teleop.set_speed = 4.0;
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
    assert!(h.state().model().teleop.autopilot);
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
    assert!(run.is_finished(), "the insertion ends at the target depth");
    let flips = run
        .views()
        .plots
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
        if h.state()
            .model()
            .shown()
            .session()
            .expect("a simulated run")
            .advice()
            .is_some()
        {
            advised = true;
            break;
        }
    }
    assert!(advised, "the controller never advised a flip");
    h.run_steps(2); // 2 simulated s
    let run = h.state().model().shown();
    assert!(
        run.session().expect("a simulated run").advice().is_some(),
        "advice waits for the clinician"
    );
    assert_eq!(
        run.session().expect("a simulated run").metrics().rotations,
        0,
        "no flip without F"
    );
    h.key_press(eframe::egui::Key::F);
    h.run_steps(2);
    let run = h.state().model().shown();
    assert_eq!(run.views().reaction_times.len(), 1, "F confirms the advice");
    assert!(
        run.views().reaction_times[0] >= 1.9,
        "{:?}",
        run.views().reaction_times
    );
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

/// One piece of text the last frame drew: what it says, where (screen rect of its galley), the
/// clip rect it was drawn in, its colour and whether egui cut it short.
#[derive(Debug)]
struct Drawn {
    text: String,
    rect: eframe::egui::Rect,
    clip: eframe::egui::Rect,
    colour: eframe::egui::Color32,
    elided: bool,
}

/// Every text shape of the harness's last frame (labels and painter text alike).
fn drawn_texts(h: &Harness<'_, GuiApp>) -> Vec<Drawn> {
    use eframe::egui::epaint::Shape;
    fn walk(shape: &Shape, clip: eframe::egui::Rect, out: &mut Vec<Drawn>) {
        match shape {
            Shape::Vec(v) => v.iter().for_each(|s| walk(s, clip, out)),
            Shape::Text(t) => out.push(Drawn {
                text: t.galley.text().to_string(),
                rect: t.galley.rect.translate(t.pos.to_vec2()),
                clip,
                colour: t.override_text_color.unwrap_or_else(|| {
                    t.galley
                        .job
                        .sections
                        .first()
                        .map_or(t.fallback_color, |s| s.format.color)
                }),
                elided: t.galley.elided,
            }),
            _ => {}
        }
    }
    let mut out = Vec::new();
    for c in &h.output().shapes {
        walk(&c.shape, c.clip_rect, &mut out);
    }
    out
}

/// The palette's colour as egui draws it.
fn palette_colour(c: needlesteer::palette::Color) -> eframe::egui::Color32 {
    let [r, g, b, a] = c.srgb8();
    eframe::egui::Color32::from_rgba_unmultiplied(r, g, b, a)
}

/// The linked app of the try (issue 27): at 1280×800 with the autopilot on, against
/// `needlesteer rig` (in process, on loopback) whose tracker goes silent for 3 s after 2.5 s of
/// motion. While the stale-data alarm holds the needle every part of the screen agrees: the
/// banner is whole (STOPPED first, nothing cut at either end, centred in the view) and says how
/// to resume in the current mode, no prediction or flip cue from the stale estimate is drawn
/// (they say they are withheld), and the link line is in the palette's alarm colour. Once the
/// tracker is back, the banner's instruction for the autopilot (one press of insert) resumes it.
#[test]
fn linked_stale_data_the_whole_screen_agrees_and_the_banner_reads_whole() {
    use needlesteer::events::Alarm;
    use needlesteer::link::rig::{Rig, RigOptions};
    use std::time::{Duration, Instant};

    let loaded = super::short_linked_scenario();
    let rig = Rig::start(
        &loaded.scenario,
        &RigOptions {
            port: 0,
            tracker_stops_after: Some(2.5),
            tracker_silent_for: Some(3.0),
            ..Default::default()
        },
    )
    .expect("rig");
    let mut model = AppModel::new(
        loaded,
        ModelConfig {
            recordings_dir: None,
            seed: 7,
            time_scale: 1.0,
        },
    );
    model.link.tracker_url = format!("igtl://{}", rig.addr());
    assert!(model.connect_link(), "{:?}", model.notice);
    model.teleop.autopilot = true; // as `--autopilot` does after connecting
    let mut h = harness_of(model);

    let good = palette_colour(needlesteer::palette::GOOD);
    let bad = palette_colour(needlesteer::palette::BAD);
    let link_line = |texts: &[Drawn]| {
        texts
            .iter()
            .find(|d| d.text.starts_with("LINK "))
            .map(|d| d.colour)
    };
    // The linked rig runs on the wall clock: frames until the guard's alarm.
    let (mut saw_prediction, mut saw_green_link) = (false, false);
    let end = Instant::now() + Duration::from_secs(20);
    let stale = |h: &Harness<'_, GuiApp>| {
        h.state()
            .model()
            .link_status()
            .is_some_and(|s| s.alarm.is_some())
    };
    while !stale(&h) {
        assert!(Instant::now() < end, "no alarm within 20 s");
        h.step();
        let texts = drawn_texts(&h);
        saw_prediction |= texts
            .iter()
            .any(|d| d.text.starts_with("at target if bevel kept: ") && !d.text.ends_with('—'));
        saw_green_link |= link_line(&texts) == Some(good);
        std::thread::sleep(Duration::from_millis(15));
    }
    assert!(
        saw_prediction,
        "a prediction was shown while the data was fresh"
    );
    assert!(
        saw_green_link,
        "the link line was green while the data was fresh"
    );
    // A few frames of the alarm, as the clinician sees it.
    for _ in 0..3 {
        std::thread::sleep(Duration::from_millis(15));
        h.step();
    }
    let m = h.state().model();
    let st = m.link_status().expect("status");
    assert_eq!(st.alarm, Some(Alarm::TrackerStale), "{st:?}");
    assert!(
        st.sample_age.is_some_and(|a| a > m.link_spec().stale_after),
        "still stale: {st:?}"
    );
    assert!(m.teleop.autopilot);
    assert!(
        m.snapshot().controller.predicted_final_error.is_some(),
        "the last fresh estimate still predicts: the overlay must withhold it"
    );

    let screen = eframe::egui::Rect::from_min_size(
        eframe::egui::Pos2::ZERO,
        eframe::egui::vec2(1280.0, 800.0),
    );
    let check_banner = |texts: &[Drawn], resume: &str| {
        let banners: Vec<&Drawn> = texts
            .iter()
            .filter(|d| d.text.starts_with("STOPPED"))
            .collect();
        assert_eq!(banners.len(), 1, "{banners:?}");
        let b = banners[0];
        assert!(
            b.text.starts_with("STOPPED: tracker data stale"),
            "{:?}",
            b.text
        );
        assert!(b.text.contains(resume), "{:?} lacks {resume:?}", b.text);
        assert!(!b.elided, "the banner is cut short: {:?}", b.text);
        // Whole: inside the view it is drawn in (its clip) and on the screen, at both ends.
        let inside = b.clip.intersect(screen).expand(0.5);
        assert!(
            inside.contains_rect(b.rect),
            "banner {:?} not inside the view {:?}",
            b.rect,
            b.clip
        );
        assert!(b.rect.width() <= b.clip.width(), "{:?}", b.rect);
        assert!(
            (b.rect.center().x - b.clip.center().x).abs() < 2.0,
            "centred: {:?} in {:?}",
            b.rect,
            b.clip
        );
        assert_eq!(b.colour, bad, "the banner is in the alarm colour");
    };

    let texts = drawn_texts(&h);
    check_banner(&texts, "to resume the autopilot, press insert (Up/W)");
    for forbidden in [
        "at target if bevel kept",
        "flip coming",
        "FLIP — press F",
        "controller advises",
    ] {
        let shown: Vec<&str> = texts
            .iter()
            .filter(|d| d.text.contains(forbidden))
            .map(|d| d.text.as_str())
            .collect();
        assert!(shown.is_empty(), "shown from stale data: {shown:?}");
    }
    for withheld in [
        "prediction withheld: data stale",
        "flip advice withheld: data stale",
    ] {
        assert!(
            texts.iter().any(|d| d.text == withheld && d.colour == bad),
            "{withheld:?} not shown in the alarm colour"
        );
    }
    assert_eq!(
        link_line(&texts),
        Some(bad),
        "the link line takes the alarm colour"
    );
    assert!(
        texts
            .iter()
            .any(|d| d.text.starts_with("LINK connected · STOPPED (data stale)")),
        "the link line says the needle is stopped"
    );

    // The autopilot off (A): the insert control is the clinician's, and so is the instruction.
    h.key_press(eframe::egui::Key::A);
    h.step();
    h.step();
    assert!(!h.state().model().teleop.autopilot);
    check_banner(
        &drawn_texts(&h),
        "to resume, release and press insert (Up/W) again once the tracker is back",
    );

    // The autopilot on again; the tracker comes back, the alarm still latches and says so.
    h.key_press(eframe::egui::Key::A);
    let stale_after = h.state().model().link_spec().stale_after;
    let end = Instant::now() + Duration::from_secs(10);
    loop {
        std::thread::sleep(Duration::from_millis(15));
        h.step();
        let st = h.state().model().link_status().expect("status");
        if st.sample_age.is_some_and(|a| a <= stale_after) {
            break;
        }
        assert!(Instant::now() < end, "the tracker never came back");
    }
    h.step();
    assert!(h.state().model().teleop.autopilot);
    let texts = drawn_texts(&h);
    check_banner(
        &texts,
        "the tracker is back: press insert (Up/W) to resume the autopilot",
    );
    assert!(
        texts
            .iter()
            .any(|d| d.text == "prediction withheld: not resumed"),
        "withheld until the press"
    );
    // What the banner says: one press of insert (a tap), and the autopilot goes on.
    h.key_down(eframe::egui::Key::ArrowUp);
    h.step();
    h.key_up(eframe::egui::Key::ArrowUp);
    let end = Instant::now() + Duration::from_secs(5);
    while !h
        .state()
        .model()
        .link_status()
        .is_some_and(|s| s.alarm.is_none() && s.speed_sent > 0.0)
    {
        assert!(
            Instant::now() < end,
            "one press did not resume the autopilot"
        );
        std::thread::sleep(Duration::from_millis(15));
        h.step();
    }
    h.step();
    let texts = drawn_texts(&h);
    assert!(!texts.iter().any(|d| d.text.starts_with("STOPPED")));
    assert!(!texts.iter().any(|d| d.text.contains("withheld")));
    assert_eq!(link_line(&texts), Some(good), "green again");
    drop(h);
    drop(rig);
}

#[test]
fn a_3d_scenario_shows_the_transverse_view_and_a_planar_one_does_not() {
    let model = |name: &str| {
        AppModel::new(
            scenario::load(name).expect("bundled scenario"),
            ModelConfig {
                recordings_dir: None,
                seed: 3,
                time_scale: 20.0,
            },
        )
    };
    let mut h = harness_of(model("steer-3d"));
    h.state_mut().model_mut().teleop.autopilot = true;
    // Sensing starts at 5 mm and the fit needs its window: 30 simulated s.
    h.run_steps(120);
    assert!(h.query_by_label("Transverse view").is_some());
    assert!(
        h.query_by_label_contains("of s_s 1.00 mm").is_some(),
        "the view states |s| against s_s"
    );
    let snap = h.state().model().snapshot();
    let view = snap.controller.transverse.expect("a 3D controller's view");
    assert!(view.predicted_landing.is_some());
    let mut planar = harness_of(model("paper-set1"));
    planar.state_mut().model_mut().teleop.autopilot = true;
    planar.run_steps(120);
    assert!(planar.query_by_label("Transverse view").is_none());
}

#[test]
fn advisory_mode_with_the_3d_controller_advises_a_roll_angle_and_f_carries_it_out() {
    let mut model = AppModel::new(
        scenario::load("steer-3d").expect("bundled scenario"),
        ModelConfig {
            recordings_dir: None,
            seed: 3,
            time_scale: 4.0,
        },
    );
    model.set_authority(needlesteer::steering::Authority::Advisory);
    model.teleop.autopilot = true;
    let mut h = harness_of(model);
    let mut steps = 0;
    while h
        .state()
        .model()
        .snapshot()
        .controller
        .advised_roll
        .is_none()
        && steps < 2000
    {
        h.run_steps(1);
        steps += 1;
    }
    let roll = h
        .state()
        .model()
        .snapshot()
        .controller
        .advised_roll
        .expect("the 3D controller advises a roll");
    assert!(
        roll.abs() > 0.1 && roll.abs() <= std::f64::consts::PI,
        "{roll}"
    );
    let before = h.state().model().snapshot().controller.flips;
    h.key_press(eframe::egui::Key::F);
    h.run_steps(1);
    assert_eq!(h.state().model().snapshot().controller.flips, before + 1);
    // F carried out the advised roll, not a half turn.
    let angle = h
        .state()
        .model()
        .shown()
        .views()
        .plots
        .events
        .iter()
        .rev()
        .find_map(|e| match e {
            Event::FlipStarted { angle, .. } => Some(*angle),
            _ => None,
        })
        .expect("the roll started");
    assert_eq!(angle, roll);
}

/// A primary or secondary press and release at `at` with Ctrl held.
fn ctrl_click(
    h: &mut Harness<'_, GuiApp>,
    at: eframe::egui::Pos2,
    button: eframe::egui::PointerButton,
) {
    use eframe::egui::{Event as E, Modifiers};
    h.event(E::ModifiersChanged(Modifiers::COMMAND));
    h.event(E::PointerMoved(at));
    for pressed in [true, false] {
        h.event(E::PointerButton {
            pos: at,
            button,
            pressed,
            modifiers: Modifiers::COMMAND,
        });
    }
    h.run_steps(2);
}

#[test]
fn with_ctrl_the_mouse_places_moves_and_takes_away_an_obstacle_and_the_plan_follows() {
    use eframe::egui::{Event as E, Modifiers, PointerButton, vec2};
    let model = AppModel::new(
        scenario::load("avoid-obstacles").expect("bundled scenario"),
        ModelConfig {
            recordings_dir: None,
            seed: 3,
            time_scale: 1.0,
        },
    );
    let mut h = harness_of(model);
    h.run_steps(3);
    let view = h.state().view_rect();
    let plan_of = |h: &Harness<'_, GuiApp>| {
        h.state()
            .model()
            .shown()
            .session()
            .and_then(|s| s.steering().plan().cloned())
    };
    let first_plan = plan_of(&h);
    // Empty tissue a quarter of the way in, well above the needle's way.
    let at = view.center() + vec2(-0.2 * view.width(), -0.33 * view.height());
    assert!(view.contains(at + vec2(0.0, -40.0)));
    ctrl_click(&mut h, at, PointerButton::Primary);
    let world = h.state().model().world().clone();
    assert_eq!(world.obstacles.len(), 3, "{:?}", h.state().model().notice);
    let placed = world.obstacles[2].center.expect("a sphere");
    assert_eq!(
        placed[0], 0.0,
        "a planar scenario's sphere is in the steering plane"
    );
    // Drag it 40 px up (toward +y in the side view, away from the way), in steps as a hand
    // would.
    h.event(E::PointerButton {
        pos: at,
        button: PointerButton::Primary,
        pressed: true,
        modifiers: Modifiers::COMMAND,
    });
    for i in 1..=8 {
        h.event(E::PointerMoved(at + vec2(0.0, -5.0 * i as f32)));
        h.run_steps(1);
    }
    let to = at + vec2(0.0, -40.0);
    h.event(E::PointerButton {
        pos: to,
        button: PointerButton::Primary,
        pressed: false,
        modifiers: Modifiers::COMMAND,
    });
    h.run_steps(2);
    let moved = h.state().model().world().obstacles[2]
        .center
        .expect("a sphere");
    assert!(moved[1] > placed[1] + 0.5, "{placed:?} -> {moved:?}");
    assert!(
        (moved[2] - placed[2]).abs() < 1e-6,
        "{placed:?} -> {moved:?}"
    );
    let events = &h.state().model().shown().views().plots.events;
    let edits = events
        .iter()
        .filter(|e| matches!(e, Event::WorldEdited { .. }))
        .count();
    assert!(edits >= 2, "{events:?}");
    assert!(
        events.iter().any(|e| matches!(e, Event::Replanned { .. })),
        "{events:?}"
    );
    // Planned again at each edit (here to the same way: the sphere is clear of it).
    let session = h.state().model().shown().session().expect("simulated");
    assert!(
        session.steering().replans() >= 2,
        "{}",
        session.steering().replans()
    );
    assert_eq!(plan_of(&h), first_plan);
    // The whole screen shows the edited world: the scene the renderer draws has it.
    assert_eq!(h.state().model().scene().obstacles.len(), 3);
    // Right-click takes it away.
    ctrl_click(&mut h, to, PointerButton::Secondary);
    assert_eq!(
        h.state().model().world().obstacles.len(),
        2,
        "{:?} {moved:?}",
        h.state().model().notice
    );
    assert_eq!(h.state().model().scene().obstacles.len(), 2);
    // Without Ctrl a click places nothing (the camera has the mouse).
    h.event(E::ModifiersChanged(Modifiers::NONE));
    for pressed in [true, false] {
        h.event(E::PointerButton {
            pos: at,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        });
    }
    h.run_steps(2);
    assert_eq!(h.state().model().world().obstacles.len(), 2);
}

#[test]
fn the_trainee_panel_starts_a_demo_attempt_and_the_result_card_shows_it_next_to_the_ghost() {
    use needlesteer::app::teaching::TeachingOptions;
    let tmp = tempfile::tempdir().expect("tempdir");
    let mut model = AppModel::new(
        scenario::load("paper-set1").expect("bundled scenario"),
        ModelConfig {
            recordings_dir: None,
            seed: 3,
            time_scale: 40.0,
        },
    );
    let opts = TeachingOptions {
        trainee: Some("ada".into()),
        db: Some(tmp.path().join("h.sqlite")),
        exercises: Some(tmp.path().join("none")),
        ..TeachingOptions::default()
    };
    assert!(model.set_teaching(&opts, false));
    model.teaching.picked = Some("off-centre".into());
    let mut h = harness_of(model);
    h.run_steps(2);
    h.get_by_label("Demo").click();
    h.run_steps(1);
    assert!(h.state().model().teaching.attempt.is_some());
    assert_eq!(
        h.state().model().live_loaded().scenario.target.deflection,
        3.0
    );
    for _ in 0..2000 {
        if h.state().model().teaching.result.is_some() {
            break;
        }
        h.run_steps(1);
    }
    h.run_steps(2);
    let res = h
        .state()
        .model()
        .teaching
        .result
        .clone()
        .expect("the attempt ended");
    assert!(
        res.outcome.passed && res.autopilot,
        "{:?}",
        res.outcome.score
    );
    let texts: Vec<String> = drawn_texts(&h).into_iter().map(|d| d.text).collect();
    for want in [
        "PASSED",
        "ghost",
        "targeting error |e|",
        "tissue damage",
        "kept as attempt",
    ] {
        assert!(
            texts.iter().any(|t| t.contains(want)),
            "{want:?} not on screen: {texts:?}"
        );
    }
    assert!(!h.state().model().snapshot().ghost.is_empty());
}

/// The overlay says when the plan in hand is an older one: a target dragged where no plan
/// reaches from the tip (the model test
/// `a_dragged_target_no_plan_reaches_keeps_the_plan_and_says_so` runs the same).
#[test]
fn the_overlay_says_when_no_new_plan_reaches_the_moved_target() {
    use needlesteer::scenario::WorldEdit;
    let mut model = crate::model::below_the_lesion_at_37_mm();
    model.teleop.paused = true;
    let mut h = harness_of(model);
    h.run_steps(2);
    assert!(h.query_by_label_contains("no new plan").is_none());
    assert!(
        h.state_mut()
            .model_mut()
            .edit_world(WorldEdit::MoveTarget { x: 0.0, y: -2.0 })
    );
    h.run_steps(2);
    let said = h
        .query_by_label_contains("no new plan (")
        .and_then(|n| n.value())
        .unwrap_or_default();
    assert!(said.ends_with("): the last one is kept"), "{said:?}");
    // Under it, the scenario key to change (the event log's warning holds it too).
    let remedy = h
        .query_all_by_label_contains("to plan: ")
        .filter_map(|n| n.value())
        .find(|v| v.starts_with("to plan: "))
        .unwrap_or_default();
    assert!(remedy.contains("planner.clearance"), "{remedy:?}");
}
