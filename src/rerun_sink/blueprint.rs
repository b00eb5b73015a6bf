//! The default viewer layout, sent with every recording, for a 1600×900 viewer: the 2D side view
//! (deflection exaggerated, as in the app) large on the left, the top view and the 3D view below
//! it; on the right s with ±s_s (a fixed ±4 s_s range, as the app's) and e with the target band,
//! then θ, speed, bevel and lateral as tabs, then the summary, events and scenario as tabs.
//! Plot legends are hidden (titles name the series); the blueprint and selection panels start
//! collapsed.
//!
//! The SDK's high-level `rerun::blueprint` API (0.36) builds containers and views but cannot set
//! view properties such as the visible time range; a 3D view queried latest-at would show only
//! the newest path segment. So the blueprint is written here from the blueprint archetypes,
//! the same records the high-level API writes, plus view properties (`VisibleTimeRanges`,
//! `EyeControls3D`, `VisualBounds2D`, `ScalarAxis`, `TimeAxis`, `PlotLegend`).

use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg, RecordingId};
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, EyeControls3D, PanelBlueprint, PlotLegend, ScalarAxis, TimeAxis,
    TimePanelBlueprint, ViewBlueprint, ViewContents, ViewportBlueprint, VisibleTimeRanges,
    VisualBounds2D,
};
use rerun::external::re_sdk_types::blueprint::components::{
    ActiveTab, AutoLayout, AutoViews, ColumnShare, ContainerKind, IncludedContent, PanelState,
    PlayState, QueryExpression, RootContainer, RowShare, TimelineName, ViewClass,
};
use rerun::external::re_sdk_types::datatypes::{
    self, Bool, Float32, Range2D, TimeRange, TimeRangeBoundary,
};
use rerun::external::re_sdk_types::external::uuid::Uuid;
use rerun::{RecordingStream, RecordingStreamBuilder, RecordingStreamResult};

use super::entities as e;
use super::side_log::{scale_label, view_bounds};
use crate::scene::SceneStatic;

/// What the layout needs beyond the static scene.
#[derive(Debug, Clone, Copy, Default)]
pub struct LayoutHints {
    /// s_s, mm: the s plot shows ±4 s_s (as the app's), so the band stays readable while the
    /// early s (the fit window filling) runs off the top and bottom. `None`: automatic.
    pub switching_threshold: Option<f64>,
}

/// A view or container of the layout.
enum Node {
    View {
        class: &'static str,
        name: String,
        origin: String,
        contents: Vec<String>,
        props: Props,
    },
    Container {
        kind: ContainerKind,
        shares: Vec<f32>,
        children: Vec<Node>,
    },
}

/// A 2D view's default bounds: ([x0, x1], [y0, y1]).
type Bounds = ([f64; 2], [f64; 2]);

/// View properties this layout sets.
#[derive(Default)]
struct Props {
    /// Show everything up to the time cursor (not only the latest value).
    history: bool,
    /// Initial eye: (position, look target), mm in world coordinates.
    eye: Option<([f32; 3], [f32; 3])>,
    /// A 2D view's initial bounds.
    bounds: Option<Bounds>,
    /// A plot's initial value range.
    range: Option<[f64; 2]>,
}

fn view(class: &'static str, name: &str, contents: &[&str]) -> Node {
    Node::View {
        class,
        name: name.to_string(),
        origin: "/".to_string(),
        contents: contents.iter().map(|s| s.to_string()).collect(),
        props: Props::default(),
    }
}

fn plot(name: &str, contents: &[&str]) -> Node {
    view("TimeSeries", name, contents)
}

fn split(kind: ContainerKind, shares: &[f32], children: Vec<Node>) -> Node {
    Node::Container {
        kind,
        shares: shares.to_vec(),
        children,
    }
}

fn plot_with(name: &str, contents: &[&str], range: Option<[f64; 2]>) -> Node {
    Node::View {
        class: "TimeSeries",
        name: name.to_string(),
        origin: "/".to_string(),
        contents: contents.iter().map(|s| s.to_string()).collect(),
        props: Props {
            range,
            ..Props::default()
        },
    }
}

/// A 2D view of `origin` showing its whole history up to the cursor.
fn view2d(name: String, origin: &str, bounds: Option<Bounds>) -> Node {
    Node::View {
        class: "2D",
        name,
        origin: format!("/{origin}"),
        contents: vec!["$origin/**".to_string()],
        props: Props {
            history: true,
            bounds,
            ..Props::default()
        },
    }
}

/// The layout for a scene, for a 1600×900 viewer: on the left the side view (large) above the
/// top view and the 3D view (and the ultrasound image); on the right s with ±s_s and e with the
/// target band, then θ, speed, bevel, lateral (and roll) as tabs, then the summary, the
/// events and the scenario as tabs.
fn layout(scene: &SceneStatic, hints: &LayoutHints) -> Node {
    split(
        ContainerKind::Horizontal,
        &[1.45, 1.0],
        vec![left_column(scene), right_column(scene, hints)],
    )
}

/// The side view (large) above the top view, the 3D view, the ultrasound image and (in 3D)
/// the transverse view.
fn left_column(scene: &SceneStatic) -> Node {
    let mid = (scene.block_depth / 2.0) as f32;
    let h = scene.half_extent as f32;
    let reach = (scene.block_depth as f32).max(4.0 * h);
    let ex = e::EXAGGERATION;
    let side = view2d(
        format!("Side: depth z →, deflection y ↑ ({})", scale_label("y", ex)),
        e::SIDE,
        Some(view_bounds(scene, true)),
    );
    let top = view2d(
        format!("Top: depth z →, lateral x ({})", scale_label("x", ex)),
        e::TOP,
        Some(view_bounds(scene, false)),
    );
    let world = Node::View {
        class: "3D",
        name: "3D (true scale)".to_string(),
        origin: format!("/{}", e::WORLD),
        // The ultrasound image is a 2D view of its own (it has no camera in 3D).
        contents: vec![
            "$origin/**".to_string(),
            format!("- /{}/**", e::ULTRASOUND_IMAGE),
        ],
        props: Props {
            history: true,
            eye: Some((
                [-0.95 * reach, 0.35 * reach, mid - 0.25 * reach],
                [0.0, 0.0, mid],
            )),
            ..Props::default()
        },
    };
    let mut lower = vec![top, world];
    let mut lower_shares = vec![1.3, 1.0];
    if scene.imaging {
        lower.push(Node::View {
            class: "2D",
            name: "Ultrasound image".to_string(),
            origin: format!("/{}", e::ULTRASOUND_IMAGE),
            contents: vec!["$origin/**".to_string()],
            props: Props::default(),
        });
        lower_shares = vec![1.2, 1.0, 0.9];
    }
    if scene.steers_3d {
        lower.push(Node::View {
            class: "2D",
            name: "Transverse: target at the centre, x →, y ↑ (mm)".to_string(),
            origin: format!("/{}", e::TRANSVERSE),
            contents: vec!["$origin/**".to_string()],
            props: Props::default(),
        });
        lower_shares.push(0.9);
    }
    split(
        ContainerKind::Vertical,
        &[2.1, 1.0],
        vec![side, split(ContainerKind::Horizontal, &lower_shares, lower)],
    )
}

/// s with ±s_s, e with the target band, the other plots as tabs, and the summary, the events
/// and the scenario as tabs.
fn right_column(scene: &SceneStatic, hints: &LayoutHints) -> Node {
    let s_range = hints
        .switching_threshold
        .filter(|ss| ss.is_finite() && *ss > 0.0)
        .map(|ss| [-4.0 * ss, 4.0 * ss]);
    let mut more = vec![
        plot("θ (rad)", &[&format!("/{}", e::PLOT_TIP_ANGLE)]),
        plot("speed (mm/s)", &[&format!("/{}", e::PLOT_SPEED)]),
        plot("bevel ±1", &[&format!("/{}", e::PLOT_BEVEL)]),
        plot("lateral x (mm)", &[&format!("/{}", e::PLOT_LATERAL)]),
    ];
    if scene.torsion {
        more.push(plot("roll base, tip (rad)", &["/plots/roll/**"]));
    }
    if !scene.obstacles.is_empty() {
        // First among the tabs: among obstacles the clearance is what a clinician watches.
        more.insert(
            0,
            plot(
                "clearance to the margins (mm): tip, ahead amber",
                &["/plots/clearance/**"],
            ),
        );
    }
    if scene.steers_3d {
        more.insert(
            0,
            plot_with(
                "transverse e, s (mm): x, y",
                &["/plots/transverse/**"],
                s_range,
            ),
        );
        more.push(plot(
            "bevel angle (rad)",
            &[&format!("/{}", e::PLOT_BEVEL_ANGLE)],
        ));
    }
    let texts = split(
        ContainerKind::Tabs,
        &[],
        vec![
            view("TextDocument", "Summary", &[&format!("/{}", e::SUMMARY)]),
            view("TextLog", "Events", &[&format!("/{}", e::EVENTS)]),
            view("TextDocument", "Scenario", &[&format!("/{}", e::SCENARIO)]),
        ],
    );
    split(
        ContainerKind::Vertical,
        &[1.15, 1.15, 0.85, 0.85],
        vec![
            plot_with(
                "s (mm), ±s_s grey",
                &[
                    &format!("/{}", e::PLOT_SURFACE),
                    "/plots/switching_threshold/**",
                ],
                s_range,
            ),
            plot(
                "e (mm): true white, measured cyan, target ±r green",
                &["/plots/deflection_error/**"],
            ),
            split(ContainerKind::Tabs, &[], more),
            texts,
        ],
    )
}

/// Writes nodes into a blueprint stream with deterministic ids.
struct Writer<'a> {
    bp: &'a RecordingStream,
    next: u128,
}

impl Writer<'_> {
    fn id(&mut self) -> Uuid {
        self.next += 1;
        // "needlesteer" in the high bytes keeps the ids recognisable and stable across runs.
        Uuid::from_u128(0x6e65_6564_6c65_7374_6565_7200_0000_0000 | self.next)
    }

    /// Log `node`; returns its blueprint path (`view/<id>` or `container/<id>`) and id.
    fn write(&mut self, node: &Node) -> RecordingStreamResult<(String, Uuid)> {
        match node {
            Node::View {
                class,
                name,
                origin,
                contents,
                props,
            } => {
                let id = self.id();
                let path = format!("view/{id}");
                self.bp.log(
                    format!("{path}/ViewContents"),
                    &ViewContents::new(contents.iter().map(|q| QueryExpression(q.as_str().into()))),
                )?;
                self.bp.log(
                    path.as_str(),
                    &ViewBlueprint::new(ViewClass((*class).into()))
                        .with_display_name(name.as_str())
                        .with_space_origin(origin.clone()),
                )?;
                if props.history {
                    let everything = |timeline: &str| datatypes::VisibleTimeRange {
                        timeline: timeline.into(),
                        range: TimeRange {
                            start: TimeRangeBoundary::Infinite,
                            end: TimeRangeBoundary::AT_CURSOR,
                        },
                    };
                    self.bp.log(
                        format!("{path}/VisibleTimeRanges"),
                        &VisibleTimeRanges::new([
                            everything(e::TIMELINE_TIME),
                            everything(e::TIMELINE_DEPTH),
                        ]),
                    )?;
                }
                if let Some(([x0, x1], [y0, y1])) = props.bounds {
                    self.bp.log(
                        format!("{path}/VisualBounds2D"),
                        &VisualBounds2D::new(Range2D {
                            x_range: [x0, x1].into(),
                            y_range: [y0, y1].into(),
                        }),
                    )?;
                }
                if *class == "TimeSeries" {
                    if let Some([lo, hi]) = props.range {
                        self.bp.log(
                            format!("{path}/ScalarAxis"),
                            &ScalarAxis::new().with_range(datatypes::Range1D([lo, hi])),
                        )?;
                    }
                    // The time axis from 0 to the cursor: the viewer's default sometimes opens a
                    // plot on a window centred on the cursor (half of it past the end of the
                    // run, the start cut off), seen with a sparse series (the target band) and
                    // on real-time recordings.
                    self.bp.log(
                        format!("{path}/TimeAxis"),
                        &TimeAxis::new().with_view_range(TimeRange {
                            start: TimeRangeBoundary::Absolute(datatypes::TimeInt(0)),
                            end: TimeRangeBoundary::AT_CURSOR,
                        }),
                    )?;
                    // No legend: it would cover data; the title names the series and colours.
                    self.bp.log(
                        format!("{path}/PlotLegend"),
                        &PlotLegend::new().with_visible(false),
                    )?;
                }
                if let Some((position, target)) = props.eye {
                    self.bp.log(
                        format!("{path}/EyeControls3D"),
                        &EyeControls3D::new()
                            .with_position(position)
                            .with_look_target(target)
                            .with_eye_up([0.0_f32, 1.0, 0.0]),
                    )?;
                }
                Ok((path, id))
            }
            Node::Container {
                kind,
                shares,
                children,
            } => {
                let mut paths = Vec::with_capacity(children.len());
                for child in children {
                    paths.push(self.write(child)?.0);
                }
                let id = self.id();
                let path = format!("container/{id}");
                let mut arch = ContainerBlueprint::new(*kind).with_contents(
                    paths
                        .iter()
                        .map(|p| IncludedContent(datatypes::EntityPath::from(p.as_str()))),
                );
                if *kind == ContainerKind::Tabs
                    && let Some(first) = paths.first()
                {
                    arch = arch
                        .with_active_tab(ActiveTab(datatypes::EntityPath::from(first.as_str())));
                }
                if !shares.is_empty() {
                    let s = shares.iter().map(|&s| Float32(s));
                    arch = match kind {
                        ContainerKind::Vertical => arch.with_row_shares(s.map(RowShare)),
                        _ => arch.with_col_shares(s.map(ColumnShare)),
                    };
                }
                self.bp.log(path.as_str(), &arch)?;
                Ok((path, id))
            }
        }
    }
}

/// The blueprint's messages for `application_id`, ready for [`RecordingStream::send_blueprint`].
fn messages(
    application_id: &'static str,
    scene: &SceneStatic,
    hints: &LayoutHints,
) -> RecordingStreamResult<Vec<LogMsg>> {
    let (bp, storage) = RecordingStreamBuilder::new(application_id)
        .recording_id(RecordingId::random())
        .blueprint()
        .memory()?;
    // The viewer reads blueprints on this timeline.
    bp.set_time_sequence("blueprint", 0);
    let mut w = Writer { bp: &bp, next: 0 };
    let (_, root) = w.write(&layout(scene, hints))?;
    bp.log(
        "viewport",
        &ViewportBlueprint::new()
            .with_root_container(RootContainer(root.into()))
            .with_auto_layout(AutoLayout(Bool(false)))
            .with_auto_views(AutoViews(Bool(false))),
    )?;
    bp.log(
        "time_panel",
        &TimePanelBlueprint::new()
            .with_timeline(TimelineName(e::TIMELINE_TIME.into()))
            .with_play_state(PlayState::Following)
            .with_state(PanelState::Collapsed),
    )?;
    // The views get the whole window: the blueprint and selection panels start collapsed
    // (a click opens them).
    for panel in ["blueprint_panel", "selection_panel"] {
        bp.log(
            panel,
            &PanelBlueprint::new().with_state(PanelState::Collapsed),
        )?;
    }
    Ok(storage.take())
}

/// Send the default layout to `rec` and make it active (and the application's default).
pub fn send_default_layout(
    rec: &RecordingStream,
    application_id: &'static str,
    scene: &SceneStatic,
) -> RecordingStreamResult<()> {
    send_layout(rec, application_id, scene, &LayoutHints::default())
}

/// [`send_default_layout`] with what the layout needs beyond the scene (the s plot's range).
pub fn send_layout(
    rec: &RecordingStream,
    application_id: &'static str,
    scene: &SceneStatic,
    hints: &LayoutHints,
) -> RecordingStreamResult<()> {
    let msgs = messages(application_id, scene, hints)?;
    let Some(blueprint_id) = msgs.iter().find_map(|m| match m {
        LogMsg::SetStoreInfo(info) => Some(info.info.store_id.clone()),
        _ => None,
    }) else {
        return Ok(());
    };
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}
