//! A trainee's report: one self-contained HTML page (no script, no external file) with the
//! curriculum's state, the best attempt at each exercise next to its ghost, and the progress of
//! every metric over the attempts as inline SVG plots. Everything is of the trainee's own
//! attempts; the controller's demos (`autopilot`) are only counted, as on the class page.

use std::collections::BTreeMap;
use std::fmt::Write;

use super::{AttemptRow, Curriculum, METRICS};
use crate::palette;

/// Width and height of one progress plot, px.
const PLOT: (f64, f64) = (360.0, 150.0);

fn hex(c: palette::Color) -> String {
    let [r, g, b, _] = c.srgb8();
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// A page's start up to and including `<body>`: the title (`needlesteer: TITLE`, already
/// escaped), the pages' shared style and `extra_css`.
pub(super) fn page_head(title: &str, extra_css: &str) -> String {
    let (good, bad) = (hex(palette::GOOD), hex(palette::BAD));
    format!(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>needlesteer: {title}</title><style>\
         body{{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;margin:24px;color:#1d1f23}}\
         h1{{font-size:22px}}h2{{font-size:17px;margin-top:28px}}\
         table{{border-collapse:collapse;font-size:13px}}\
         td,th{{border:1px solid #c8ccd2;padding:4px 8px;text-align:right}}\
         th{{background:#eef0f3}}td.l,th.l{{text-align:left;white-space:nowrap}}\
         .pass{{color:{good};font-weight:bold}}.fail{{color:{bad};font-weight:bold}}\
         {extra_css}</style></head><body>"
    )
}

/// Escape text for HTML.
pub(super) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

pub(super) fn when(unix: u64) -> String {
    let [y, m, d, hh, mm, _] = crate::wall_clock::civil_utc(unix);
    format!("{y:04}-{m:02}-{d:02} {hh:02}:{mm:02}")
}

/// The report of `trainee`'s `attempts` (oldest first) over `curriculum`.
pub fn report_html(trainee: &str, attempts: &[AttemptRow], curriculum: &Curriculum) -> String {
    let mut h = String::with_capacity(64 * 1024 + attempts.len() * 200);
    let (own, ghost) = (hex(palette::MODE2), hex(palette::THRESHOLD));
    h.push_str(&page_head(
        &format!("{}'s training", esc(trainee)),
        ".plots{display:flex;flex-wrap:wrap;gap:12px}figure{margin:0}figcaption{font-size:12px}",
    ));
    let (demos, mine): (Vec<&AttemptRow>, Vec<&AttemptRow>) =
        attempts.iter().partition(|a| a.autopilot);
    let _ = write!(
        h,
        "<h1>{name}: {n} attempts</h1><p>{d} demos flown by the controller are counted apart \
         (the plots draw them hollow).</p>",
        name = esc(trainee),
        n = mine.len(),
        d = demos.len()
    );
    // The curriculum's state.
    let mut by_exercise: BTreeMap<&str, Vec<&AttemptRow>> = BTreeMap::new();
    for &a in &mine {
        by_exercise
            .entry(a.exercise_id.as_str())
            .or_default()
            .push(a);
    }
    curriculum_table(&mut h, curriculum, &by_exercise, &demos);
    best_table(&mut h, curriculum, &by_exercise);
    progress_plots(&mut h, attempts, &own, &ghost);
    h.push_str("</div></body></html>\n");
    h
}

/// The curriculum's state: each exercise with its attempts, passes, best |e|, its ghost's and
/// the demos.
fn curriculum_table(
    h: &mut String,
    curriculum: &Curriculum,
    by_exercise: &BTreeMap<&str, Vec<&AttemptRow>>,
    demos: &[&AttemptRow],
) {
    h.push_str(
        "<h2>Curriculum</h2><table id=\"curriculum\"><tr><th class=\"l\">exercise</th>\
         <th class=\"l\">pass rule</th><th>attempts</th><th>passed</th><th>best |e| (mm)</th>\
         <th>ghost |e| (mm)</th><th>demos</th></tr>",
    );
    for ex in &curriculum.exercises {
        let tries = by_exercise
            .get(ex.spec.id.as_str())
            .cloned()
            .unwrap_or_default();
        let passed = tries.iter().filter(|a| a.passed).count();
        let best = best_attempt(&tries);
        let cell = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.2}"));
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}. {}</td><td class=\"l\">{}</td><td>{}</td>\
             <td class=\"{}\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            ex.spec.order,
            esc(&ex.spec.title),
            esc(&ex.pass_text()),
            tries.len(),
            if passed > 0 { "pass" } else { "fail" },
            if tries.is_empty() {
                "not tried".to_string()
            } else {
                format!("{passed} of {}", tries.len())
            },
            cell(best.and_then(|a| a.metrics.get("error_mm").copied())),
            cell(best.and_then(|a| a.ghost.get("error_mm").copied())),
            demos.iter().filter(|a| a.exercise_id == ex.spec.id).count(),
        );
    }
    h.push_str("</table>");
}

/// The best attempt at each exercise against its ghost, in the curriculum's order, then any
/// exercise it no longer has.
fn best_table(
    h: &mut String,
    curriculum: &Curriculum,
    by_exercise: &BTreeMap<&str, Vec<&AttemptRow>>,
) {
    // The best attempt at each exercise against its ghost.
    h.push_str("<h2>Best attempts against the controller's ghost</h2><table id=\"best\"><tr><th class=\"l\">exercise</th><th class=\"l\">when</th>");
    for m in METRICS {
        let _ = write!(h, "<th>{}</th>", esc(&labelled(m.label, m.unit)));
    }
    h.push_str("</tr>");
    // In the curriculum's order, then any exercise it no longer has.
    let mut ids: Vec<&str> = curriculum
        .exercises
        .iter()
        .map(|e| e.spec.id.as_str())
        .filter(|id| by_exercise.contains_key(id))
        .collect();
    ids.extend(
        by_exercise
            .keys()
            .filter(|k| !ids.contains(k))
            .copied()
            .collect::<Vec<_>>(),
    );
    for id in ids {
        let Some(best) = by_exercise.get(id).and_then(|t| best_attempt(t)) else {
            continue;
        };
        for (who, values) in [("you", &best.metrics), ("ghost", &best.ghost)] {
            let _ = write!(
                h,
                "<tr><td class=\"l\">{}{}</td><td class=\"l\">{}</td>",
                esc(id),
                if who == "ghost" { " (ghost)" } else { "" },
                if who == "ghost" {
                    String::new()
                } else {
                    when(best.finished_unix)
                }
            );
            for m in METRICS {
                let _ = write!(
                    h,
                    "<td>{}</td>",
                    values
                        .get(m.key)
                        .map_or("—".into(), |v| value_text(*v, m.unit))
                );
            }
            h.push_str("</tr>");
        }
    }
    h.push_str("</table>");
}

/// Every metric's progress per attempt, the trainee's and the ghost's (in colours `own` and
/// `ghost`; demos hollow).
fn progress_plots(h: &mut String, attempts: &[AttemptRow], own: &str, ghost: &str) {
    // Progress of every metric.
    h.push_str("<h2>Progress</h2><div class=\"plots\">");
    let hollow: Vec<bool> = attempts.iter().map(|a| a.autopilot).collect();
    for m in METRICS {
        let own_v: Vec<(usize, f64)> = attempts
            .iter()
            .enumerate()
            .filter_map(|(i, a)| a.metrics.get(m.key).map(|v| (i, *v)))
            .collect();
        if own_v.is_empty() {
            continue;
        }
        let ghost_v: Vec<(usize, f64)> = attempts
            .iter()
            .enumerate()
            .filter_map(|(i, a)| a.ghost.get(m.key).map(|v| (i, *v)))
            .collect();
        let _ = write!(
            h,
            "<figure>{}<figcaption>{} per attempt: <span style=\"color:{own}\">you</span>, \
             <span style=\"color:{ghost}\">ghost</span></figcaption></figure>",
            svg_plot(m.key, &own_v, &ghost_v, &hollow, own, ghost),
            esc(&labelled(m.label, m.unit)),
        );
    }
}

/// The best attempt: a passed one first, then the smallest |error|.
pub(super) fn best_attempt<'a>(tries: &[&'a AttemptRow]) -> Option<&'a AttemptRow> {
    let key = |a: &AttemptRow| {
        (
            !a.passed,
            a.metrics.get("error_mm").copied().unwrap_or(f64::INFINITY),
        )
    };
    tries.iter().copied().min_by(|a, b| {
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    })
}

/// The plot of `key` over attempts `0..hollow.len()`: the trainee's values `own` and the
/// ghost's, each `(attempt, value)`; `hollow[i]`: attempt i was a demo.
fn svg_plot(
    key: &str,
    own: &[(usize, f64)],
    ghost: &[(usize, f64)],
    hollow: &[bool],
    own_color: &str,
    ghost_color: &str,
) -> String {
    let n = hollow.len();
    let (w, h) = PLOT;
    let (left, right, top, bottom) = (44.0, 8.0, 8.0, 22.0);
    let all = own.iter().chain(ghost).map(|(_, v)| *v);
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let (lo, hi) = if hi - lo < 1e-9 {
        (lo - 1.0, hi + 1.0)
    } else {
        (lo, hi)
    };
    let x = |i: usize| left + (w - left - right) * (i as f64 + 0.5) / n.max(1) as f64;
    let y = |v: f64| top + (h - top - bottom) * (1.0 - (v - lo) / (hi - lo));
    let line = |pts: &[(usize, f64)]| {
        pts.iter()
            .map(|(i, v)| format!("{:.1},{:.1}", x(*i), y(*v)))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut s = format!(
        "<svg id=\"plot-{key}\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
         viewBox=\"0 0 {w} {h}\"><rect x=\"{left}\" y=\"{top}\" width=\"{}\" height=\"{}\" \
         fill=\"#f7f8fa\" stroke=\"#c8ccd2\"/>",
        w - left - right,
        h - top - bottom
    );
    for v in [lo, hi] {
        let _ = write!(
            s,
            "<text x=\"{}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"end\">{}</text>",
            left - 4.0,
            y(v) + 3.0,
            short(v)
        );
    }
    let _ = write!(
        s,
        "<text x=\"{}\" y=\"{}\" font-size=\"10\" text-anchor=\"middle\">attempt 1 … {n}</text>",
        (left + w - right) / 2.0,
        h - 6.0
    );
    if ghost.len() > 1 {
        let _ = write!(
            s,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{ghost_color}\" stroke-width=\"1.5\" \
             stroke-dasharray=\"4 3\"/>",
            line(ghost)
        );
    }
    if own.len() > 1 {
        let _ = write!(
            s,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{own_color}\" stroke-width=\"2\"/>",
            line(own)
        );
    }
    // Points only while they stay readable.
    if own.len() <= 200 {
        for (i, v) in own {
            let fill = if hollow.get(*i).copied().unwrap_or(false) {
                format!("fill=\"none\" stroke=\"{own_color}\"")
            } else {
                format!("fill=\"{own_color}\"")
            };
            let _ = write!(
                s,
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"2.5\" {fill}/>",
                x(*i),
                y(*v)
            );
        }
    }
    s.push_str("</svg>");
    s
}

/// "label (unit)", or the label alone for a count.
fn labelled(label: &str, unit: &str) -> String {
    if unit.is_empty() {
        label.to_string()
    } else {
        format!("{label} ({unit})")
    }
}

/// A value as a table shows it: a count whole, anything else to 0.01.
fn value_text(v: f64, unit: &str) -> String {
    if unit.is_empty() {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}

fn short(v: f64) -> String {
    match v.abs() {
        a if a >= 1000.0 => format!("{v:.0}"),
        a if a >= 100.0 => format!("{v:.1}"),
        _ => format!("{v:.2}"),
    }
}
