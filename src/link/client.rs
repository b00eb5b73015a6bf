//! needlesteer's side of the wire: the tracker, robot and publish connections (one TCP
//! connection where the URLs are the same) and the messages it reads and writes, mapped into
//! the insertion frame by [`Frames`] (`docs/link.md`). Units: mm, rad.

use std::sync::mpsc::{Receiver, RecvTimeoutError, sync_channel};
use std::time::{Duration, Instant};

use glam::DVec3;

use super::command::NeedleCommand;
use super::connection::{Connection, ConnectionCounts, Incoming};
use super::frames::Frames;
use super::igtl::{self, Content, IgtlString, Message, PointElement, Timestamp, Transform};
use super::image_frame::transverse_frame;
use crate::scenario::{IgtlUrl, LinkSpec, UltrasoundSpec};
use crate::sensing::image::TransverseFrame;

/// Device name of the published tip estimate. OpenIGTLink device names hold at most 20 bytes,
/// so `NeedleTipEstimateToReference` (28) cannot be sent; this is its 20-byte form, parallel to
/// the tracker's `NeedleTipToReference`.
pub const ESTIMATE_DEVICE: &str = "NeedleEstToReference";
/// Device name of the published target point.
pub const TARGET_DEVICE: &str = "Target";
/// Device name of the published plan: a `POINT` list along it, entry to target.
pub const PLAN_DEVICE: &str = "Plan";

/// One tracked tip pose, in the insertion frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerSample {
    /// When it arrived.
    pub arrival: Instant,
    /// The acquisition time from the message header, s since 1970 (`None`: the header had 0).
    pub acquired: Option<f64>,
    /// Tip position, mm.
    pub position: DVec3,
    /// Tip direction (unit), when the message had an orientation.
    pub direction: Option<DVec3>,
}

/// One tracked target position (`link.target_device`), in the insertion frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetSample {
    /// When it arrived.
    pub arrival: Instant,
    /// Target position, mm.
    pub position: DVec3,
}

/// One robot state report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotReport {
    /// When it arrived.
    pub arrival: Instant,
    /// Inserted length, mm.
    pub depth: f64,
    /// Axial roll of the needle base modulo 2π, rad in (−π, π].
    pub roll_wrapped: f64,
}

/// One transverse ultrasound frame from the tracker's connection.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageSample {
    /// When it arrived.
    pub arrival: Instant,
    /// The acquisition time from the message header, s since 1970 (`None`: the header had 0).
    pub acquired: Option<f64>,
    /// The frame, in the insertion frame.
    pub frame: TransverseFrame,
}

/// What arrived, sorted by meaning.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkInput {
    /// A tip pose from the tracker.
    Tracker(TrackerSample),
    /// Where the tracker sees the target (`link.target_device`).
    Target(TargetSample),
    /// An ultrasound frame (with `link.image_device` set).
    Image(Box<ImageSample>),
    /// An ultrasound frame that cannot be used, and why (dropped and counted).
    BadImage(String),
    /// A state report from the robot.
    Robot(RobotReport),
    /// A message with a device name or type needlesteer does not use.
    Ignored,
}

/// Which connection plays which part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Roles {
    tracker: usize,
    robot: usize,
    publish: Option<usize>,
}

/// The link's connections and devices.
pub struct LinkClient {
    connections: Vec<Connection>,
    roles: Roles,
    inbox: Receiver<Incoming>,
    frames: Frames,
    tip_device: String,
    target_device: String,
    image_device: Option<String>,
    ultrasound: UltrasoundSpec,
    base_device: String,
    command_device: String,
}

/// Per-connection state for the UI and reports.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ConnectionStatus {
    /// The URL.
    pub url: String,
    /// Its roles: "tracker", "robot", "publish".
    pub roles: Vec<&'static str>,
    /// Up now.
    pub connected: bool,
    /// Counters.
    pub counts: ConnectionCounts,
    /// The last error, if any.
    pub last_error: Option<String>,
}

impl LinkClient {
    /// Open the connections `spec` names (tracker and robot are required); ultrasound frames
    /// (with `link.image_device`) are read with `ultrasound`'s settings. Returns at once: the
    /// connections come up in the background.
    pub fn open(spec: &LinkSpec, ultrasound: &UltrasoundSpec) -> Result<Self, String> {
        let tracker = IgtlUrl::parse(
            spec.tracker
                .as_deref()
                .ok_or("no tracker URL: give --tracker igtl://HOST:PORT or link.tracker")?,
        )?;
        let robot = IgtlUrl::parse(
            spec.robot
                .as_deref()
                .ok_or("no robot URL: give --robot igtl://HOST:PORT or link.robot")?,
        )?;
        let publish = spec.publish.as_deref().map(IgtlUrl::parse).transpose()?;
        let frames = Frames::from_row_major(&spec.reference_to_insertion)
            .map_err(|e| format!("link.reference_to_insertion {e}"))?;
        let timeout = Duration::from_secs_f64(spec.connect_timeout.clamp(0.01, 60.0));
        let (tx, inbox) = sync_channel(super::connection::INBOX_CAPACITY);
        let mut urls: Vec<IgtlUrl> = Vec::new();
        let mut index_of = |u: IgtlUrl| match urls.iter().position(|x| *x == u) {
            Some(i) => i,
            None => {
                urls.push(u);
                urls.len() - 1
            }
        };
        let roles = Roles {
            tracker: index_of(tracker),
            robot: index_of(robot),
            publish: publish.map(&mut index_of),
        };
        let connections = urls
            .into_iter()
            .enumerate()
            .map(|(i, u)| Connection::open(u, i, timeout, tx.clone()))
            .collect();
        Ok(Self {
            connections,
            roles,
            inbox,
            frames,
            tip_device: spec.tip_device.clone(),
            target_device: spec.target_device.clone(),
            image_device: spec.image_device.clone(),
            ultrasound: ultrasound.clone(),
            base_device: spec.base_device.clone(),
            command_device: spec.command_device.clone(),
        })
    }

    /// The frames in use.
    pub fn frames(&self) -> &Frames {
        &self.frames
    }

    /// True while the robot's connection is up.
    pub fn robot_connected(&self) -> bool {
        self.connections[self.roles.robot].is_connected()
    }

    /// True while the tracker's connection is up.
    pub fn tracker_connected(&self) -> bool {
        self.connections[self.roles.tracker].is_connected()
    }

    /// Wait up to `timeout` for the next message and sort it; `None` on time-out.
    pub fn recv(&self, timeout: Duration) -> Option<LinkInput> {
        match self.inbox.recv_timeout(timeout) {
            Ok(m) => Some(self.sort(&m)),
            Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => None,
        }
    }

    /// The next message if one is waiting.
    pub fn try_recv(&self) -> Option<LinkInput> {
        self.inbox.try_recv().ok().map(|m| self.sort(&m))
    }

    fn sort(&self, m: &Incoming) -> LinkInput {
        let msg = &m.message;
        let acquired = (!msg.timestamp.is_zero()).then(|| msg.timestamp.as_secs_f64());
        let from_tracker = m.from == self.roles.tracker;
        let from_robot = m.from == self.roles.robot;
        // With images, the tip comes from them alone.
        let tip_device = match &self.image_device {
            Some(_) => None,
            None => Some(self.tip_device.as_str()),
        };
        let is_tip = from_tracker && tip_device == Some(msg.device_name.as_str());
        let is_target = from_tracker && msg.device_name == self.target_device;
        let target = |p: [f32; 3]| {
            let [x, y, z] = p.map(f64::from);
            let position = self.frames.to_insertion(DVec3::new(x, y, z));
            // A pose that is not finite is dropped, never steered to.
            if position.is_finite() {
                LinkInput::Target(TargetSample {
                    arrival: m.arrival,
                    position,
                })
            } else {
                LinkInput::Ignored
            }
        };
        match &msg.content {
            Content::Transform(t) if is_target => target(t.translation()),
            Content::Position(p) if is_target => target(p.position),
            Content::Image(img)
                if from_tracker && self.image_device.as_deref() == Some(&*msg.device_name) =>
            {
                match transverse_frame(img, &self.frames, &self.ultrasound) {
                    Ok(frame) => LinkInput::Image(Box::new(ImageSample {
                        arrival: m.arrival,
                        acquired,
                        frame,
                    })),
                    Err(e) => LinkInput::BadImage(e),
                }
            }
            Content::Transform(t) if is_tip => {
                let [tx, ty, tz] = t.translation();
                let rot = t.rotation_column_major();
                let dir = DVec3::new(rot[6] as f64, rot[7] as f64, rot[8] as f64);
                LinkInput::Tracker(TrackerSample {
                    arrival: m.arrival,
                    acquired,
                    position: self
                        .frames
                        .to_insertion(DVec3::new(tx as f64, ty as f64, tz as f64)),
                    direction: (dir.length_squared() > 0.25)
                        .then(|| self.frames.direction_to_insertion(dir.normalize())),
                })
            }
            Content::Position(p) if is_tip => {
                let [x, y, z] = p.position;
                LinkInput::Tracker(TrackerSample {
                    arrival: m.arrival,
                    acquired,
                    position: self
                        .frames
                        .to_insertion(DVec3::new(x as f64, y as f64, z as f64)),
                    direction: None,
                })
            }
            Content::Transform(t) if from_robot && msg.device_name == self.base_device => {
                let rot = t.rotation_column_major();
                LinkInput::Robot(RobotReport {
                    arrival: m.arrival,
                    depth: t.translation()[2] as f64,
                    roll_wrapped: (rot[1] as f64).atan2(rot[0] as f64),
                })
            }
            _ => LinkInput::Ignored,
        }
    }

    /// Close every connection after what was sent: the sending sides are shut at once, then
    /// each peer has up to `linger` to read the rest and close its side before the
    /// connections are dropped. Nothing is sent or reconnected afterwards.
    pub fn close(&mut self, linger: Duration) {
        for c in &self.connections {
            c.shut_sending();
        }
        let deadline = Instant::now() + linger;
        while Instant::now() < deadline && !self.connections.iter().all(Connection::is_closed) {
            std::thread::sleep(Duration::from_millis(2));
        }
        for c in &mut self.connections {
            c.end();
        }
    }

    /// Send a command to the robot; false if it could not be sent now.
    pub fn send_command(&self, cmd: &NeedleCommand) -> bool {
        let msg = Message {
            device_name: self.command_device.clone(),
            timestamp: Timestamp::now(),
            content: Content::String(IgtlString::new(cmd.to_text())),
        };
        match igtl::encode(&msg) {
            Ok(frame) => self.connections[self.roles.robot].send(&frame),
            Err(_) => false,
        }
    }

    /// Publish the estimated tip (insertion frame, mm; direction unit) and the target (insertion
    /// frame, mm) to the publish connection, if there is one.
    pub fn publish(&self, tip: DVec3, direction: DVec3, target: DVec3, target_radius: f64) {
        let Some(i) = self.roles.publish else {
            return;
        };
        let p = self.frames.to_reference(tip);
        let d = self
            .frames
            .direction_to_reference(direction)
            .normalize_or_zero();
        // Any frame with z along the needle: x ⟂ z in the reference's x–z plane where possible.
        let helper = if d.y.abs() < 0.9 { DVec3::Y } else { DVec3::X };
        let x = helper.cross(d).normalize_or_zero();
        let y = d.cross(x);
        let rot = [
            x.x as f32, x.y as f32, x.z as f32, y.x as f32, y.y as f32, y.z as f32, d.x as f32,
            d.y as f32, d.z as f32,
        ];
        let now = Timestamp::now();
        let tip_msg = Message {
            device_name: ESTIMATE_DEVICE.into(),
            timestamp: now,
            content: Content::Transform(Transform::from_rotation_translation(
                rot,
                [p.x as f32, p.y as f32, p.z as f32],
            )),
        };
        let t = self.frames.to_reference(target);
        let target_msg = Message {
            device_name: TARGET_DEVICE.into(),
            timestamp: now,
            content: Content::Point(vec![PointElement {
                name: "Target".into(),
                group: "needlesteer".into(),
                rgba: [230, 60, 60, 255],
                position: [t.x as f32, t.y as f32, t.z as f32],
                diameter: (2.0 * target_radius) as f32,
                owner: String::new(),
            }]),
        };
        for m in [tip_msg, target_msg] {
            if let Ok(frame) = igtl::encode(&m) {
                self.connections[i].send(&frame);
            }
        }
    }

    /// Publish the plan (insertion frame, mm) as a `POINT` list (`Plan`: points `Plan-000`,
    /// `Plan-001`, … in order along it), if there is a publish connection; none when `points`
    /// is empty. 3D Slicer shows it as a markups list.
    pub fn publish_plan(&self, points: &[DVec3]) {
        let Some(i) = self.roles.publish else {
            return;
        };
        if points.is_empty() {
            return;
        }
        let [r, g, b, _] = crate::palette::DESIRED.srgb8();
        let elements = points
            .iter()
            .enumerate()
            .map(|(k, q)| {
                let p = self.frames.to_reference(*q);
                PointElement {
                    name: format!("Plan-{k:03}"),
                    group: "needlesteer-plan".into(),
                    rgba: [r, g, b, 255],
                    position: [p.x as f32, p.y as f32, p.z as f32],
                    diameter: 0.5,
                    owner: String::new(),
                }
            })
            .collect();
        let msg = Message {
            device_name: PLAN_DEVICE.into(),
            timestamp: Timestamp::now(),
            content: Content::Point(elements),
        };
        if let Ok(frame) = igtl::encode(&msg) {
            self.connections[i].send(&frame);
        }
    }

    /// Each connection's state.
    pub fn status(&self) -> Vec<ConnectionStatus> {
        self.connections
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let mut roles = Vec::new();
                if i == self.roles.tracker {
                    roles.push("tracker");
                }
                if i == self.roles.robot {
                    roles.push("robot");
                }
                if self.roles.publish == Some(i) {
                    roles.push("publish");
                }
                ConnectionStatus {
                    url: c.url().to_string(),
                    roles,
                    connected: c.is_connected(),
                    counts: c.counts(),
                    last_error: c.last_error(),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_published_device_names_fit_the_header() {
        for name in [ESTIMATE_DEVICE, TARGET_DEVICE] {
            let m = Message {
                device_name: name.into(),
                timestamp: Timestamp::now(),
                content: Content::Transform(Transform::IDENTITY),
            };
            assert!(igtl::encode(&m).is_ok(), "{name}");
        }
    }
}
