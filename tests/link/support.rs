//! Shared helpers of the link tests: short linked scenarios and a scripted OpenIGTLink peer (a
//! loopback server that sends what a test tells it and records the commands it receives).

#![allow(dead_code)]

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use needlesteer::link::NeedleCommand;
use needlesteer::link::igtl::{self, Content, Decoded, Decoder, Message, Timestamp, Transform};
use needlesteer::scenario::{self, Scenario};

/// A short linked insertion: 40 mm at 5 mm/s with a strongly curving needle, so flips come
/// within seconds of wall-clock time.
pub fn short_scenario() -> Scenario {
    let mut sc = scenario::load("teaching").expect("bundled").scenario;
    sc.insertion.depth = 40.0;
    sc.insertion.speed = 5.0;
    sc.needle.curvature = 0.006;
    sc.controller.holdoff = 1.0;
    sc.insertion.max_time = Some(30.0);
    sc
}

/// A sphere obstacle named `name` at `center` (mm) with `radius` and `margin` (mm).
pub fn sphere(name: &str, center: [f64; 3], radius: f64, margin: f64) -> scenario::ObstacleSpec {
    scenario::ObstacleSpec::sphere(name, center, radius, margin)
}

/// The scenario linked to one URL for tracker and robot.
pub fn linked_to(mut sc: Scenario, addr: SocketAddr) -> Scenario {
    let url = format!("igtl://{addr}");
    sc.link.tracker = Some(url.clone());
    sc.link.robot = Some(url);
    sc
}

/// A tip pose frame at (0, y, z), identity rotation, stamped now.
pub fn tip_frame(y: f32, z: f32) -> Vec<u8> {
    transform_frame("NeedleTipToReference", [0.0, y, z])
}

/// A tip pose frame at (0, y, z) with the acquisition timestamp `stamp`.
pub fn tip_frame_at(y: f32, z: f32, stamp: Timestamp) -> Vec<u8> {
    stamped_frame("NeedleTipToReference", [0.0, y, z], stamp)
}

/// A robot state frame: inserted `d` mm, roll 0.
pub fn base_frame(d: f32) -> Vec<u8> {
    transform_frame("NeedleBaseToRobot", [0.0, 0.0, d])
}

fn transform_frame(device: &str, t: [f32; 3]) -> Vec<u8> {
    stamped_frame(device, t, Timestamp::now())
}

fn stamped_frame(device: &str, t: [f32; 3], stamp: Timestamp) -> Vec<u8> {
    igtl::encode(&Message {
        device_name: device.into(),
        timestamp: stamp,
        content: Content::Transform(Transform::from_rotation_translation(
            [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            t,
        )),
    })
    .expect("encode")
}

/// A command as the peer received it.
#[derive(Debug, Clone, Copy)]
pub struct Received {
    /// When it arrived.
    pub at: Instant,
    /// The command.
    pub command: NeedleCommand,
}

/// A scripted peer: accepts connections on a free loopback port; for each it runs `script`
/// with the stream (to send frames) while a reader thread records every NeedleCommand.
pub struct ScriptedPeer {
    /// Its address.
    pub addr: SocketAddr,
    /// Every command received, in order.
    pub commands: Arc<Mutex<Vec<Received>>>,
    /// Every other message received, in order.
    pub others: Arc<Mutex<Vec<Message>>>,
    /// Connections accepted so far.
    pub accepted: Arc<Mutex<u32>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl ScriptedPeer {
    /// Start; `script(connection_number, stream, stop)` runs once per accepted connection.
    pub fn start<F>(script: F) -> Self
    where
        F: Fn(u32, &mut TcpStream, &AtomicBool) + Send + 'static,
    {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
        let addr = listener.local_addr().expect("addr");
        listener.set_nonblocking(true).expect("nonblocking");
        let commands = Arc::new(Mutex::new(Vec::new()));
        let others = Arc::new(Mutex::new(Vec::new()));
        let accepted = Arc::new(Mutex::new(0u32));
        let stop = Arc::new(AtomicBool::new(false));
        let (c, o, a, s) = (
            commands.clone(),
            others.clone(),
            accepted.clone(),
            stop.clone(),
        );
        let thread = std::thread::spawn(move || {
            while !s.load(Ordering::Acquire) {
                match listener.accept() {
                    Ok((mut stream, _)) => {
                        stream.set_nonblocking(false).ok();
                        stream.set_nodelay(true).ok();
                        let n = {
                            let mut g = a.lock().unwrap();
                            *g += 1;
                            *g
                        };
                        let reader = stream.try_clone().expect("clone");
                        let (c2, o2, s2) = (c.clone(), o.clone(), s.clone());
                        std::thread::spawn(move || record(reader, &c2, &o2, &s2));
                        script(n, &mut stream, &s);
                        let _ = stream.shutdown(std::net::Shutdown::Both);
                    }
                    Err(e) if e.kind() == ErrorKind::WouldBlock => {
                        std::thread::sleep(Duration::from_millis(5))
                    }
                    Err(_) => break,
                }
            }
        });
        Self {
            addr,
            commands,
            others,
            accepted,
            stop,
            thread: Some(thread),
        }
    }

    /// The commands so far.
    pub fn received(&self) -> Vec<Received> {
        self.commands.lock().unwrap().clone()
    }
}

impl Drop for ScriptedPeer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn record(
    mut stream: TcpStream,
    out: &Mutex<Vec<Received>>,
    others: &Mutex<Vec<Message>>,
    stop: &AtomicBool,
) {
    stream
        .set_read_timeout(Some(Duration::from_millis(50)))
        .ok();
    let mut dec = Decoder::new();
    let mut buf = [0u8; 4096];
    while !stop.load(Ordering::Acquire) {
        match stream.read(&mut buf) {
            Ok(0) => return,
            Ok(n) => dec.push(&buf[..n]),
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => continue,
            Err(_) => return,
        }
        while let Ok(Some(d)) = dec.next() {
            let Decoded::Message(m) = d else { continue };
            match &m.content {
                Content::String(s) if m.device_name == "NeedleCommand" => {
                    let command = NeedleCommand::parse(&s.text).expect("needlesteer's own command");
                    out.lock().unwrap().push(Received {
                        at: Instant::now(),
                        command,
                    });
                }
                _ => others.lock().unwrap().push(m),
            }
        }
    }
}

/// Send one frame; false once the connection is gone.
pub fn send(stream: &mut TcpStream, frame: &[u8]) -> bool {
    stream.write_all(frame).is_ok()
}

/// `needlesteer rig --scenario FILE --port 0 --json` plus `extra`, started: the child (its
/// standard error's first line already read) and the `igtl://` URL it printed.
pub fn spawn_rig(
    scenario: &std::path::Path,
    extra: &[&str],
) -> (
    std::process::Child,
    std::io::BufReader<std::process::ChildStderr>,
    String,
) {
    use std::io::BufRead;
    use std::process::{Command, Stdio};
    let mut rig = Command::new(env!("CARGO_BIN_EXE_needlesteer"))
        .arg("rig")
        .arg("--scenario")
        .arg(scenario)
        .args(["--port", "0", "--json"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start rig");
    let mut err = std::io::BufReader::new(rig.stderr.take().expect("stderr"));
    let mut line = String::new();
    err.read_line(&mut line).expect("rig's first line");
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("igtl://"))
        .unwrap_or_else(|| panic!("no URL in {line:?}"))
        .to_string();
    (rig, err, url)
}

/// An in-process rig of `sc` on a free loopback port, with `options` otherwise.
pub fn rig_on_a_free_port(
    sc: &Scenario,
    options: needlesteer::link::rig::RigOptions,
) -> needlesteer::link::rig::Rig {
    needlesteer::link::rig::Rig::start(
        sc,
        &needlesteer::link::rig::RigOptions { port: 0, ..options },
    )
    .expect("rig")
}
