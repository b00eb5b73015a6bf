//! The default viewer layout, sent with every recording: the 3D view of the needle in tissue
//! (showing the whole path so far) above the event log, beside the time-series plots with ±s_s on
//! the same plot as s.
//!
//! The SDK's high-level `rerun::blueprint` API (0.36) builds containers and views but cannot set
//! view properties such as the visible time range; a 3D view queried latest-at would show only
//! the newest path segment. So the blueprint is written here from the blueprint archetypes,
//! the same records the high-level API writes, plus `VisibleTimeRanges` and `EyeControls3D`.

use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg, RecordingId};
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, EyeControls3D, TimePanelBlueprint, ViewBlueprint, ViewContents,
    ViewportBlueprint, VisibleTimeRanges,
};
use rerun::external::re_sdk_types::blueprint::components::{
    AutoLayout, AutoViews, ColumnShare, ContainerKind, IncludedContent, PlayState, QueryExpression,
    RootContainer, RowShare, TimelineName, ViewClass,
};
use rerun::external::re_sdk_types::datatypes::{self, Bool, Float32, TimeRange, TimeRangeBoundary};
use rerun::external::re_sdk_types::external::uuid::Uuid;
use rerun::{RecordingStream, RecordingStreamBuilder, RecordingStreamResult};

use super::entities as e;
use crate::scene::SceneStatic;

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

/// View properties this layout sets.
#[derive(Default)]
struct Props {
    /// Show everything up to the time cursor (not only the latest value).
    history: bool,
    /// Initial eye: (position, look target), mm in world coordinates.
    eye: Option<([f32; 3], [f32; 3])>,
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

/// The layout for a scene: the eye looks at the middle of the block from the side, slightly
/// from above and in front, so depth runs left to right and deflection up.
fn layout(scene: &SceneStatic) -> Node {
    let mid = (scene.block_depth / 2.0) as f32;
    let h = scene.half_extent as f32;
    let reach = (scene.block_depth as f32).max(4.0 * h);
    let world = Node::View {
        class: "3D",
        name: "Needle in tissue".to_string(),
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
        },
    };
    let texts = split(
        ContainerKind::Tabs,
        &[],
        vec![
            view("TextLog", "Events", &[&format!("/{}", e::EVENTS)]),
            view("TextDocument", "Summary", &[&format!("/{}", e::SUMMARY)]),
            view("TextDocument", "Scenario", &[&format!("/{}", e::SCENARIO)]),
        ],
    );
    let bottom = if scene.imaging {
        let image = Node::View {
            class: "2D",
            name: "Ultrasound image".to_string(),
            origin: format!("/{}", e::ULTRASOUND_IMAGE),
            contents: vec!["$origin/**".to_string()],
            props: Props::default(),
        };
        split(ContainerKind::Horizontal, &[1.4, 1.0], vec![texts, image])
    } else {
        texts
    };
    let (top_share, bottom_share) = if scene.imaging {
        (2.0, 1.3)
    } else {
        (3.0, 1.0)
    };
    let left = split(
        ContainerKind::Vertical,
        &[top_share, bottom_share],
        vec![world, bottom],
    );
    let mut bottom_plots = vec![plot("Bevel (±1)", &[&format!("/{}", e::PLOT_BEVEL)])];
    if scene.torsion {
        bottom_plots.push(plot("Roll: base and tip (rad)", &["/plots/roll/**"]));
    }
    bottom_plots.push(plot(
        "Out of plane x (mm)",
        &[&format!("/{}", e::PLOT_OUT_OF_PLANE)],
    ));
    let right = split(
        ContainerKind::Vertical,
        &[1.6, 1.3, 1.0, 1.0],
        vec![
            plot(
                "Sliding surface s and ±s_s (mm)",
                &[
                    &format!("/{}", e::PLOT_SURFACE),
                    "/plots/switching_threshold/**",
                ],
            ),
            plot("Deflection error e (mm)", &["/plots/deflection_error/**"]),
            split(
                ContainerKind::Horizontal,
                &[],
                vec![
                    plot("Tip angle θ (rad)", &[&format!("/{}", e::PLOT_TIP_ANGLE)]),
                    plot("Insertion speed (mm/s)", &[&format!("/{}", e::PLOT_SPEED)]),
                ],
            ),
            split(ContainerKind::Horizontal, &[], bottom_plots),
        ],
    );
    split(ContainerKind::Horizontal, &[3.0, 2.0], vec![left, right])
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
) -> RecordingStreamResult<Vec<LogMsg>> {
    let (bp, storage) = RecordingStreamBuilder::new(application_id)
        .recording_id(RecordingId::random())
        .blueprint()
        .memory()?;
    // The viewer reads blueprints on this timeline.
    bp.set_time_sequence("blueprint", 0);
    let mut w = Writer { bp: &bp, next: 0 };
    let (_, root) = w.write(&layout(scene))?;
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
            .with_play_state(PlayState::Following),
    )?;
    Ok(storage.take())
}

/// Send the default layout to `rec` and make it active (and the application's default).
pub fn send_default_layout(
    rec: &RecordingStream,
    application_id: &'static str,
    scene: &SceneStatic,
) -> RecordingStreamResult<()> {
    let msgs = messages(application_id, scene)?;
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
