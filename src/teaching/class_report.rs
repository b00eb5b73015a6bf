//! The teacher's page across trainees: one self-contained HTML page (no script, no external
//! file) with each trainee's state at each exercise of the curriculum and each exercise's state
//! across the class. Counts are of the trainees' own attempts; the controller's demos
//! (`autopilot`) are listed apart, and pass nothing for anyone.

use std::collections::BTreeMap;
use std::fmt::Write;

use super::report::{best_attempt, esc, page_head, when};
use super::{AttemptRow, Curriculum};

/// A trainee's attempts at each exercise, and their demos.
#[derive(Default)]
struct Trainee<'a> {
    own: BTreeMap<&'a str, Vec<&'a AttemptRow>>,
    demos: usize,
    last: u64,
}

/// The median of `v`, `None` when it is empty.
fn median(v: Vec<f64>) -> Option<f64> {
    (!v.is_empty()).then(|| crate::stats::median(&v))
}

fn mm(v: Option<f64>) -> String {
    v.map_or("—".to_string(), |v| format!("{v:.2}"))
}

/// The class page of every trainee's `attempts` (any order) over `curriculum`.
pub fn class_report_html(attempts: &[AttemptRow], curriculum: &Curriculum) -> String {
    let mut trainees: BTreeMap<&str, Trainee> = BTreeMap::new();
    for a in attempts {
        let t = trainees.entry(a.trainee.as_str()).or_default();
        t.last = t.last.max(a.finished_unix);
        if a.autopilot {
            t.demos += 1;
        } else {
            t.own.entry(a.exercise_id.as_str()).or_default().push(a);
        }
    }
    let own_count: usize = trainees
        .values()
        .map(|t| t.own.values().map(Vec::len).sum::<usize>())
        .sum();
    let mut h = String::with_capacity(16 * 1024 + trainees.len() * curriculum.exercises.len() * 80);
    h.push_str(&page_head(
        "the class",
        ".none{color:#8a9099}small{color:#5a6068}",
    ));
    let _ = write!(
        h,
        "<h1>The class: {} trainee{}, {own_count} attempts of their own</h1>\
         <p>Each cell: attempts passed of attempts made, and the best |e| at the target (mm). \
         The controller's demos are counted apart and pass nothing.</p>",
        trainees.len(),
        if trainees.len() == 1 { "" } else { "s" }
    );
    trainees_table(&mut h, &trainees, curriculum);
    exercises_table(&mut h, &trainees, curriculum);
    h.push_str("</table></body></html>\n");
    h
}

/// Trainees down, exercises across: each cell the passes of the attempts made and the best |e|.
fn trainees_table(h: &mut String, trainees: &BTreeMap<&str, Trainee>, curriculum: &Curriculum) {
    // Trainees down, exercises across.
    h.push_str(
        "<h2>Trainees</h2><table id=\"trainees\"><tr><th class=\"l\">trainee</th>\
         <th>passed</th>",
    );
    for ex in &curriculum.exercises {
        let _ = write!(
            h,
            "<th title=\"{}\">{}</th>",
            esc(&ex.spec.title),
            ex.spec.order
        );
    }
    h.push_str("<th>demos</th><th class=\"l\">last attempt</th></tr>");
    for (name, t) in trainees {
        let passed = curriculum
            .exercises
            .iter()
            .filter(|ex| {
                t.own
                    .get(ex.spec.id.as_str())
                    .is_some_and(|v| v.iter().any(|a| a.passed))
            })
            .count();
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}</td><td>{passed} of {}</td>",
            esc(name),
            curriculum.exercises.len()
        );
        for ex in &curriculum.exercises {
            match t.own.get(ex.spec.id.as_str()) {
                None => h.push_str("<td class=\"none\">—</td>"),
                Some(tries) => {
                    let n_pass = tries.iter().filter(|a| a.passed).count();
                    let best = best_attempt(tries).and_then(|a| a.metrics.get("error_mm"));
                    let _ = write!(
                        h,
                        "<td class=\"{}\">{n_pass}/{}<br><small>{}</small></td>",
                        if n_pass > 0 { "pass" } else { "fail" },
                        tries.len(),
                        mm(best.copied())
                    );
                }
            }
        }
        let _ = write!(
            h,
            "<td>{}</td><td class=\"l\">{}</td></tr>",
            t.demos,
            when(t.last)
        );
    }
    h.push_str("</table>");
}

/// Each exercise across the class: who tried and passed it, and the medians of the best |e|
/// and of the ghost's.
fn exercises_table(h: &mut String, trainees: &BTreeMap<&str, Trainee>, curriculum: &Curriculum) {
    // Each exercise across the class.
    h.push_str(
        "<h2>Exercises</h2><table id=\"exercises\"><tr><th class=\"l\">exercise</th>\
         <th class=\"l\">pass rule</th><th>trainees tried</th><th>trainees passed</th>\
         <th>attempts passed</th><th>median best |e| (mm)</th><th>median ghost |e| (mm)</th></tr>",
    );
    for ex in &curriculum.exercises {
        let id = ex.spec.id.as_str();
        let tries: Vec<&Vec<&AttemptRow>> =
            trainees.values().filter_map(|t| t.own.get(id)).collect();
        let made: usize = tries.iter().map(|v| v.len()).sum();
        let passed: usize = tries
            .iter()
            .map(|v| v.iter().filter(|a| a.passed).count())
            .sum();
        let who_passed = tries.iter().filter(|v| v.iter().any(|a| a.passed)).count();
        let bests: Vec<&AttemptRow> = tries.iter().filter_map(|v| best_attempt(v)).collect();
        let own_e = median(
            bests
                .iter()
                .filter_map(|a| a.metrics.get("error_mm").map(|e| e.abs()))
                .collect(),
        );
        let ghost_e = median(
            bests
                .iter()
                .filter_map(|a| a.ghost.get("error_mm").map(|e| e.abs()))
                .collect(),
        );
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}. {}</td><td class=\"l\">{}</td><td>{}</td><td>{who_passed}</td>\
             <td>{}</td><td>{}</td><td>{}</td></tr>",
            ex.spec.order,
            esc(&ex.spec.title),
            esc(&ex.pass_text()),
            tries.len(),
            if made == 0 {
                "—".to_string()
            } else {
                format!("{passed} of {made}")
            },
            mm(own_e),
            mm(ghost_e)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(trainee: &str, exercise: &str, passed: bool, error: f64, autopilot: bool) -> AttemptRow {
        AttemptRow {
            id: 0,
            trainee: trainee.into(),
            exercise_id: exercise.into(),
            title: String::new(),
            hash: String::new(),
            started_unix: 1_800_000_000,
            finished_unix: 1_800_000_060,
            seed: 1,
            trial: 0,
            mode: "automatic".into(),
            autopilot,
            passed,
            ghost_passed: true,
            recording_dir: None,
            metrics: [("error_mm".to_string(), error)].into(),
            ghost: [("error_mm".to_string(), 0.1)].into(),
        }
    }

    #[test]
    fn the_class_page_counts_own_attempts_per_trainee_and_exercise_and_demos_apart() {
        let c = Curriculum::bundled();
        let attempts = [
            row("Ada <A>", "first-insertion", false, 2.5, false),
            row("Ada <A>", "first-insertion", true, 0.4, false),
            row("Ada <A>", "off-centre", true, 0.2, true),
            row("grace", "off-centre", false, 1.8, false),
        ];
        let page = class_report_html(&attempts, &c);
        assert!(
            page.contains("2 trainees, 3 attempts of their own"),
            "{page:.300}"
        );
        assert!(page.contains("Ada &lt;A&gt;") && !page.contains("<A>"));
        assert!(page.contains("id=\"trainees\"") && page.contains("id=\"exercises\""));
        // Ada: first-insertion passed once in two (best 0.40 mm); the demo passes nothing.
        assert!(page.contains("<td class=\"pass\">1/2<br><small>0.40</small></td>"));
        assert!(
            page.contains("<td>1 of 10</td>"),
            "Ada passed one exercise of ten"
        );
        // Grace: off-centre tried once, not passed.
        assert!(page.contains("<td class=\"fail\">0/1<br><small>1.80</small></td>"));
        assert!(page.contains("<td>0 of 10</td>"));
        // The exercise rows: first-insertion tried by one trainee and passed by one, 1 of 2
        // attempts; off-centre tried by one, passed by none.
        assert!(page.contains("<td>1</td><td>1</td><td>1 of 2</td><td>0.40</td><td>0.10</td>"));
        assert!(page.contains("<td>1</td><td>0</td><td>0 of 1</td><td>1.80</td><td>0.10</td>"));
        assert!(!page.contains("<script") && !page.contains("src=\"http"));
    }

    #[test]
    fn medians_of_odd_and_even_counts() {
        assert_eq!(median(vec![]), None);
        assert_eq!(median(vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), Some(2.5));
    }
}
