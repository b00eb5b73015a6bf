//! Teaching: the bundled curriculum (every pass mark within the controller's reach), the score
//! and the ghost on the same draws, a teacher's exercise files and their errors, the history's
//! SQLite file (schema versions, two writers at once, foreign and damaged files left alone, a
//! killed writer), the report in a real browser.

use std::path::Path;
use std::process::Command;

use needlesteer::teaching::{
    AttemptOutcome, Curriculum, Exercise, History, HistoryError, NewAttempt, ScoreKeeper,
    report_html, run_autopilot_attempt,
};

fn exercise(id: &str) -> Exercise {
    Curriculum::bundled()
        .find(id)
        .unwrap_or_else(|| panic!("no bundled exercise {id}"))
        .clone()
}

#[test]
fn the_curriculum_has_ten_ordered_exercises_and_the_controller_passes_each() {
    let c = Curriculum::bundled();
    assert!(c.refused.is_empty(), "{:?}", c.refused);
    assert!(
        (8..=10).contains(&c.exercises.len()),
        "{}",
        c.exercises.len()
    );
    let orders: Vec<u32> = c.exercises.iter().map(|e| e.spec.order).collect();
    assert!(orders.windows(2).all(|w| w[0] < w[1]), "{orders:?}");
    let modes: Vec<_> = c.exercises.iter().map(|e| e.spec.mode).collect();
    for m in [
        needlesteer::steering::Authority::Advisory,
        needlesteer::steering::Authority::Manual,
    ] {
        assert!(modes.contains(&m), "the curriculum has a {m:?} exercise");
    }
    assert!(c.exercises.iter().any(|e| e.loaded.scenario.is_3d()));
    assert!(
        c.exercises
            .iter()
            .any(|e| !e.loaded.scenario.obstacles.is_empty())
    );
    assert!(
        c.exercises
            .iter()
            .any(|e| !e.loaded.scenario.target.motion.is_none())
    );
    // The pass marks are within the controller's reach: its own attempt passes every one.
    for e in &c.exercises {
        let o = run_autopilot_attempt(e, 1, 0);
        assert!(o.passed, "{}: {:?}", e.spec.id, o.score);
        assert!(o.ghost_passed, "{}", e.spec.id);
    }
}

#[test]
fn the_ghost_at_the_autopilots_speed_is_the_autopilot_and_scores_alike() {
    let e = exercise("off-centre");
    let o = run_autopilot_attempt(&e, 3, 2);
    // Same draws, same controller, same speed: the same run, scored by the same keeper.
    let (a, g) = (&o.score, &o.ghost.score);
    assert!(a.reached && g.reached);
    assert!((a.error_mm - g.error_mm).abs() < 1e-9, "{a:?} vs {g:?}");
    assert_eq!(a.rotations, g.rotations);
    assert!((a.tissue_damage_mm2 - g.tissue_damage_mm2).abs() < 1e-6);
    assert!((a.path_length_mm - g.path_length_mm).abs() < 1e-6);
    assert!(
        a.path_length_mm >= 120.0 && a.path_inefficiency_pct >= 0.0,
        "{a:?}"
    );
    assert!(a.tissue_damage_mm2 > 0.0, "a bent path sweeps the shaft");
    assert!(o.ghost.path.len() > 10);
}

#[test]
fn a_trainee_who_never_flips_in_manual_mode_scores_worse_than_the_ghost() {
    use needlesteer::plant::TrialDraw;
    use needlesteer::session::Session;
    use needlesteer::steering::Authority;
    let e = exercise("manual");
    let sc = needlesteer::teaching::interactive(&e.loaded.scenario);
    let mut s = Session::new(&sc, &TrialDraw::draw(&sc, 4, 0));
    s.set_authority(Authority::Manual);
    let mut keeper = ScoreKeeper::new(s.tip_position());
    let mut profile = Vec::new();
    // Insert at 2 mm/s, stop for 3 s half way, go on: two speed corrections.
    while !s.is_finished() {
        let speed = if (30.0..33.0).contains(&s.time()) {
            0.0
        } else {
            2.0
        };
        s.step(0.05, speed, &mut keeper);
        needlesteer::teaching::push_step(&mut profile, 0.05, speed);
        assert!(s.time() < 600.0);
    }
    let m = s.metrics();
    let score = keeper.score(s.tip_position(), &m, s.target_position(), 2.0, &[]);
    let o = AttemptOutcome::of(&e, 4, 0, score, &profile);
    eprintln!(
        "never flipped: |e| {:.2} mm; the ghost: |e| {:.2} mm, {} rotations",
        o.score.error_mm.abs(),
        o.ghost.score.error_mm.abs(),
        o.ghost.score.rotations
    );
    assert_eq!(o.score.rotations, 0);
    assert_eq!(o.score.speed_corrections, 2, "{:?}", o.score);
    assert!(
        o.score.error_mm.abs() > o.ghost.score.error_mm.abs() + 1.0,
        "{:?} vs ghost {:?}",
        o.score,
        o.ghost.score
    );
    assert!(!o.passed && o.ghost_passed);
    // The ghost kept the trainee's 3 s pause: 120 mm at 2 mm/s and the pause.
    assert!(
        (62.9..63.5).contains(&o.ghost.score.elapsed_s),
        "{:?}",
        o.ghost.score
    );
}

#[test]
fn a_teachers_exercise_file_gets_the_usual_messages_and_a_taken_id_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let write = |name: &str, text: &str| std::fs::write(dir.path().join(name), text).unwrap();
    write(
        "a.toml",
        "[exercise]\nid = \"deep\"\ntitle = \"Deep target\"\ntext = \"Go deeper.\"\norder = 20\n\
         base = \"paper-set1\"\n[exercise.pass]\nerror_mm = 1.0\n[scenario.insertion]\ndepth = 140.0\n",
    );
    write(
        "b.toml",
        "[exercise]\nid = \"bad-speed\"\ntitle = \"t\"\ntext = \"t\"\nbase = \"paper-set1\"\n\
         [exercise.pass]\nerror_mm = 1.0\n[scenario.insertion]\nspeed = -3.0\n",
    );
    write(
        "c.toml",
        "[exercise]\nid = \"first-insertion\"\ntitle = \"t\"\ntext = \"t\"\nbase = \"paper-set1\"\n\
         [exercise.pass]\nerror_mm = 1.0\n",
    );
    write(
        "d.toml",
        "[exercise]\nid = \"x\"\ntitle = \"t\"\ntext = \"t\"\nbase = \"paper-set1\"\n\
         [exercise.pass]\nerror_mm = 50.0\n",
    );
    write("e.toml", "[exercise]\nid = \"y\"\ncolour = 3\n");
    let c = Curriculum::with_folder(dir.path());
    let deep = c.find("deep").expect("the teacher's exercise");
    assert_eq!(deep.loaded.scenario.insertion.depth, 140.0);
    assert_eq!(c.exercises.last().map(|e| e.spec.id.as_str()), Some("deep"));
    let refused: Vec<String> = c.refused.iter().map(|e| e.to_string()).collect();
    assert_eq!(refused.len(), 4, "{refused:#?}");
    let has = |file: &str, what: &str| {
        assert!(
            refused.iter().any(|r| r.contains(file) && r.contains(what)),
            "{file}: {what} not in {refused:#?}"
        )
    };
    has("b.toml", "insertion.speed");
    has("c.toml", "taken");
    has("d.toml", "exercise.pass.error_mm");
    has("e.toml", "colour");
    // The hash tells a changed exercise from the one before.
    let changed = Exercise::from_toml(
        &std::fs::read_to_string(dir.path().join("a.toml"))
            .unwrap()
            .replace("140.0", "130.0"),
        "a2.toml",
        None,
    )
    .unwrap();
    assert_ne!(changed.hash, deep.hash);
}

fn record(h: &mut History, trainee: &str, e: &Exercise, trial: u64) -> i64 {
    record_as(h, trainee, e, trial, true)
}

/// As [`record`], the attempt marked the trainee's own (`autopilot` false) or a demo.
fn record_as(h: &mut History, trainee: &str, e: &Exercise, trial: u64, autopilot: bool) -> i64 {
    let o = run_autopilot_attempt(e, 1, trial);
    h.record(&NewAttempt {
        trainee,
        exercise: e,
        started_unix: 1_800_000_000 + trial,
        finished_unix: 1_800_000_060 + trial,
        seed: 1,
        trial,
        autopilot,
        outcome: &o,
        recording_dir: None,
    })
    .expect("record")
}

#[test]
fn the_history_keeps_attempts_with_both_scores_across_reopening() {
    let dir = tempfile::tempdir().expect("tempdir");
    let db = dir.path().join("sub/history.sqlite");
    let e = exercise("first-insertion");
    {
        let mut h = History::open(&db).expect("a new history");
        assert_eq!(h.schema_version().unwrap(), 2);
        record(&mut h, "ada", &e, 0);
        record(&mut h, "ada", &e, 1);
        record(&mut h, "grace", &e, 0);
    }
    let h = History::open(&db).expect("reopened");
    assert_eq!(
        h.trainees().unwrap(),
        vec![("ada".to_string(), 2), ("grace".to_string(), 1)]
    );
    let ada = h.attempts(Some("ada")).unwrap();
    assert_eq!(ada.len(), 2);
    let a = &ada[0];
    assert!(a.passed && a.ghost_passed && a.autopilot);
    assert_eq!(a.exercise_id, "first-insertion");
    assert_eq!(a.hash, e.hash);
    for key in [
        "error_mm",
        "tissue_damage_mm2",
        "path_length_mm",
        "rotations",
    ] {
        assert!(
            a.metrics.contains_key(key) && a.ghost.contains_key(key),
            "{key}: {a:?}"
        );
    }
    assert!(!h.has_trainee("nobody").unwrap());
    assert_eq!(h.integrity().unwrap(), "ok");
}

#[test]
fn a_version_1_history_is_migrated_and_a_newer_one_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let db = dir.path().join("h.sqlite");
    drop(History::open(&db).unwrap());
    // Back to version 1 (as a build before the index wrote it).
    raw_sql(
        &db,
        "DROP INDEX attempts_by_trainee; PRAGMA user_version = 1;",
    );
    let h = History::open(&db).expect("migrated");
    assert_eq!(h.schema_version().unwrap(), 2);
    drop(h);
    raw_sql(&db, "PRAGMA user_version = 9;");
    let before = std::fs::read(&db).unwrap();
    match History::open(&db) {
        Err(HistoryError::Newer { found: 9, .. }) => {}
        other => panic!("{:?}", other.err()),
    }
    assert_eq!(std::fs::read(&db).unwrap(), before, "left untouched");
}

/// Run `sql` on `db` directly (the same bundled SQLite), as another program would.
fn raw_sql(db: &Path, sql: &str) {
    let c = rusqlite::Connection::open(db).expect("open raw");
    c.execute_batch(sql).expect("raw SQL");
}

#[test]
fn a_foreign_or_damaged_file_is_refused_and_left_untouched() {
    let dir = tempfile::tempdir().expect("tempdir");
    let junk = dir.path().join("notes.sqlite");
    std::fs::write(&junk, b"these are my notes, not a database\n".repeat(200)).unwrap();
    let before = std::fs::read(&junk).unwrap();
    let err = History::open(&junk).err().expect("refused").to_string();
    assert!(
        err.contains("not a needlesteer history") && err.contains("untouched"),
        "{err}"
    );
    assert_eq!(std::fs::read(&junk).unwrap(), before);
    // Another program's SQLite database.
    let other = dir.path().join("other.sqlite");
    raw_sql(
        &other,
        "CREATE TABLE recipes (name TEXT); INSERT INTO recipes VALUES ('soup');",
    );
    let before = std::fs::read(&other).unwrap();
    let err = History::open(&other).err().expect("refused").to_string();
    assert!(
        err.contains("another program") && err.contains("recipes"),
        "{err}"
    );
    assert_eq!(std::fs::read(&other).unwrap(), before);
}

#[test]
fn two_writers_at_once_lose_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let db = dir.path().join("h.sqlite");
    drop(History::open(&db).unwrap());
    let e = exercise("first-insertion");
    let o = run_autopilot_attempt(&e, 1, 0);
    let writers: Vec<_> = ["ada", "grace"]
        .into_iter()
        .map(|name| {
            let (db, e, o) = (db.clone(), e.clone(), o.clone());
            std::thread::spawn(move || {
                let mut h = History::open(&db).expect("open");
                for trial in 0..40 {
                    h.record(&NewAttempt {
                        trainee: name,
                        exercise: &e,
                        started_unix: trial,
                        finished_unix: trial,
                        seed: 1,
                        trial,
                        autopilot: true,
                        outcome: &o,
                        recording_dir: None,
                    })
                    .expect("record while the other writes");
                }
            })
        })
        .collect();
    for w in writers {
        w.join().expect("writer");
    }
    let h = History::open(&db).unwrap();
    assert_eq!(
        h.trainees().unwrap(),
        vec![("ada".to_string(), 40), ("grace".to_string(), 40)]
    );
    assert_eq!(h.attempts(None).unwrap().len(), 80);
}

#[test]
fn a_killed_writer_loses_at_most_the_attempt_in_progress() {
    let dir = tempfile::tempdir().expect("tempdir");
    let db = dir.path().join("h.sqlite");
    let mut child = Command::new(env!("CARGO_BIN_EXE_needlesteer"))
        .args([
            "trainee",
            "attempt",
            "--trainee",
            "ada",
            "--exercise",
            "first-insertion",
        ])
        .args(["--repeat", "100000", "--db"])
        .arg(&db)
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let start = std::time::Instant::now();
    let count = |db: &Path| {
        History::open(db)
            .ok()
            .and_then(|h| h.attempts(None).ok())
            .map_or(0, |a| a.len())
    };
    while count(&db) < 3 {
        assert!(start.elapsed().as_secs() < 120, "no attempts recorded");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child.kill().expect("kill -9");
    child.wait().expect("reaped");
    let h = History::open(&db).expect("opens after the kill");
    assert_eq!(h.integrity().unwrap(), "ok");
    let attempts = h.attempts(None).unwrap();
    assert!(attempts.len() >= 3);
    // Every attempt recorded is whole: its metrics and its ghost's.
    for a in &attempts {
        assert!(
            a.metrics.contains_key("error_mm") && a.ghost.contains_key("error_mm"),
            "{a:?}"
        );
    }
}

/// Several processes opening a history that does not exist yet, at once: each sees either
/// nothing or the whole first migration (never tables without the application id), and none is
/// told the file is locked.
#[test]
fn processes_creating_one_history_at_once_all_open_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    for round in 0..12 {
        let db = dir.path().join(format!("h{round}.sqlite"));
        let children: Vec<_> = (0..6)
            .map(|_| {
                Command::new(env!("CARGO_BIN_EXE_needlesteer"))
                    .args(["trainee", "list", "--db"])
                    .arg(&db)
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .expect("spawn")
            })
            .collect();
        for c in children {
            let out = c.wait_with_output().expect("wait");
            assert!(
                out.status.success(),
                "round {round}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
}

#[test]
fn the_report_has_the_curriculum_the_best_attempts_and_a_plot_per_metric() {
    let dir = tempfile::tempdir().expect("tempdir");
    let db = dir.path().join("h.sqlite");
    let mut h = History::open(&db).unwrap();
    let c = Curriculum::bundled();
    for (i, id) in ["first-insertion", "off-centre", "first-insertion"]
        .iter()
        .enumerate()
    {
        record_as(
            &mut h,
            "Ada <Lovelace> & co",
            c.find(id).unwrap(),
            i as u64,
            false,
        );
    }
    record(&mut h, "Ada <Lovelace> & co", c.find("layers").unwrap(), 3);
    let attempts = h.attempts(Some("Ada <Lovelace> & co")).unwrap();
    let page = report_html("Ada <Lovelace> & co", &attempts, &c);
    // The demo is counted apart: three attempts of her own.
    assert!(
        page.contains(": 3 attempts</h1><p>1 demos flown by the controller"),
        "{page:.600}"
    );
    assert!(page.contains("Ada &lt;Lovelace&gt; &amp; co"));
    assert!(!page.contains("<Lovelace>"));
    assert!(page.contains("id=\"curriculum\"") && page.contains("id=\"best\""));
    assert!(
        page.contains("id=\"plot-error_mm\"") && page.contains("id=\"plot-tissue_damage_mm2\"")
    );
    assert!(page.contains("not tried"), "untried exercises are listed");
    assert!(
        !page.contains("<script") && !page.contains("src=\"http"),
        "self-contained"
    );
}

#[test]
fn the_report_renders_in_headless_chromium() {
    let chromium = std::env::var_os("NEEDLESTEER_CHROMIUM")
        .map(std::path::PathBuf::from)
        .or_else(|| {
            ["chromium", "chromium-browser"]
                .iter()
                .map(|n| Path::new("/usr/bin").join(n))
                .find(|p| p.is_file())
        })
        .expect(
            "chromium is missing: run the tests through scripts/test.sh (it installs Debian's \
             chromium), or apt-get install chromium",
        );
    let dir = tempfile::tempdir().expect("tempdir");
    let db = dir.path().join("h.sqlite");
    let mut h = History::open(&db).unwrap();
    let c = Curriculum::bundled();
    for (i, id) in ["first-insertion", "off-centre", "first-insertion", "layers"]
        .iter()
        .enumerate()
    {
        record_as(&mut h, "ada", c.find(id).unwrap(), i as u64, false);
    }
    let page = dir.path().join("report.html");
    std::fs::write(
        &page,
        report_html("ada", &h.attempts(Some("ada")).unwrap(), &c),
    )
    .unwrap();
    let shot = dir.path().join("shot.png");
    let out = Command::new(&chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
        ])
        .arg("--window-size=1200,1400")
        .arg(format!(
            "--user-data-dir={}",
            dir.path().join("profile").display()
        ))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("run chromium");
    assert!(
        shot.is_file(),
        "no screenshot: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The DOM as the browser built it has the tables and the plots.
    let dump_dom = |page: &Path, profile: &str| {
        let out = Command::new(&chromium)
            .args(["--headless", "--no-sandbox", "--disable-gpu"])
            .arg(format!(
                "--user-data-dir={}",
                dir.path().join(profile).display()
            ))
            .arg("--dump-dom")
            .arg(format!("file://{}", page.display()))
            .output()
            .expect("run chromium");
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let dom = dump_dom(&page, "profile2");
    assert!(
        dom.contains("id=\"curriculum\"") && dom.contains("<svg"),
        "{dom:.400}"
    );
    // The teacher's page across trainees, as the browser builds it.
    let class = dir.path().join("class.html");
    std::fs::write(
        &class,
        needlesteer::teaching::class_report_html(&h.attempts(None).unwrap(), &c),
    )
    .unwrap();
    let class_dom = dump_dom(&class, "profile3");
    assert!(
        class_dom.contains("id=\"trainees\"") && class_dom.contains("id=\"exercises\""),
        "{class_dom:.400}"
    );
    // It rendered: the screenshot is not blank (the tables' lines and the plots' colours).
    let png = std::fs::read(&shot).unwrap();
    assert!(png.len() > 20_000, "{} bytes: a blank page?", png.len());
    if let Some(keep) = std::env::var_os("NEEDLESTEER_KEEP_REPORT_SHOT") {
        std::fs::copy(&shot, keep).unwrap();
    }
}

/// Run the binary with `args`: (exit code, stdout, stderr).
fn cli(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_needlesteer"))
        .args(args)
        .output()
        .expect("run needlesteer");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_trainee_commands_list_export_report_and_refuse_bad_input_clearly() {
    let dir = tempfile::tempdir().expect("tempdir");
    let db = dir.path().join("h.sqlite");
    let db = db.to_str().unwrap();
    let (code, out, _) = cli(&["trainee", "exercises", "--json"]);
    assert_eq!(code, 0);
    let list: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let list = list.as_array().expect("a list");
    assert_eq!(list.len(), 10);
    for e in list {
        for key in ["id", "title", "pass"] {
            assert!(e.get(key).is_some_and(|v| v.is_string()), "{key} in {e}");
        }
    }
    // Two processes writing at once lose nothing.
    let spawn = |name: &str| {
        Command::new(env!("CARGO_BIN_EXE_needlesteer"))
            .args([
                "trainee",
                "attempt",
                "--trainee",
                name,
                "--exercise",
                "off-centre",
            ])
            .args(["--repeat", "15", "--db", db])
            .stdout(std::process::Stdio::null())
            .spawn()
            .expect("spawn")
    };
    let (mut a, mut b) = (spawn("ada"), spawn("grace"));
    assert!(a.wait().unwrap().success() && b.wait().unwrap().success());
    let (code, out, _) = cli(&["trainee", "list", "--db", db]);
    assert_eq!(code, 0);
    assert!(
        out.contains("ada") && out.contains("15 attempts") && out.contains("grace"),
        "{out}"
    );
    let (code, out, _) = cli(&["trainee", "export", "--csv", "--db", db]);
    assert_eq!(code, 0);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 31, "a header and 30 attempts");
    assert!(
        lines[0].starts_with("attempt,trainee,exercise") && lines[0].contains("ghost_error_mm")
    );
    let page = dir.path().join("r.html");
    let (code, out, _) = cli(&[
        "trainee",
        "report",
        "--trainee",
        "ada",
        "--db",
        db,
        "--out",
        page.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    assert!(
        out.contains("15 attempts of ada (15 of them the controller's demos)"),
        "{out}"
    );
    // `trainee attempt` flies demos: the report counts them apart.
    let report = std::fs::read_to_string(&page).unwrap();
    assert!(
        report.contains("0 attempts</h1><p>15 demos flown by the controller"),
        "{report:.600}"
    );
    assert!(report.contains("<svg"), "the plots draw the demos");
    // The teacher's page across trainees: both, their attempts here all the controller's demos.
    let class = dir.path().join("class.html");
    let (code, out, _) = cli(&[
        "trainee",
        "report",
        "--all",
        "--db",
        db,
        "--out",
        class.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    assert!(out.contains("30 attempts of 2 trainees"), "{out}");
    let class = std::fs::read_to_string(&class).unwrap();
    assert!(
        class.contains(">ada<") && class.contains(">grace<") && class.contains("<td>15</td>"),
        "{class:.600}"
    );
    let (code, _, err) = cli(&["trainee", "report", "--db", db, "--out", "x.html"]);
    assert_ne!(code, 0);
    assert!(err.contains("<--trainee <TRAINEE>|--all>"), "{err}");
    // Bad input: a clear error and a non-zero exit.
    let (code, _, err) = cli(&[
        "trainee",
        "report",
        "--trainee",
        "nobody",
        "--db",
        db,
        "--out",
        "x.html",
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("no trainee \"nobody\"") && err.contains("ada"),
        "{err}"
    );
    let (code, _, err) = cli(&[
        "trainee",
        "attempt",
        "--trainee",
        "ada",
        "--exercise",
        "nope",
        "--db",
        db,
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("no exercise \"nope\"") && err.contains("first-insertion"),
        "{err}"
    );
    let notes = dir.path().join("notes.txt");
    std::fs::write(&notes, "not a database, just notes\n".repeat(100)).unwrap();
    let (code, _, err) = cli(&["trainee", "list", "--db", notes.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("not a needlesteer history"), "{err}");
}
