//! The app's linked run: connecting to a tracker and a robot over OpenIGTLink, its status and its frames, disconnecting.

use super::*;

impl AppModel {
    /// True while linked to a tracker and a robot.
    pub fn is_linked(&self) -> bool {
        self.live.link_urls().is_some()
    }

    /// Whether the run shown is a linked one, live or replayed: what it shows was measured,
    /// with no simulated truth behind it.
    pub fn shows_linked_run(&self) -> bool {
        self.shown().session().is_none()
    }

    /// The newest ultrasound frame of the linked run shown: live, the newest received; in a
    /// linked run's replay, the newest its journal kept at the slider's instant.
    pub fn received_image(&self) -> Option<std::sync::Arc<crate::link::ReceivedImage>> {
        self.shown().received_image()
    }

    /// The live link's state (None when simulated).
    pub fn link_status(&self) -> Option<&LinkStatus> {
        self.live.link_status()
    }

    /// The link's settings in use (the scenario's `[link]` table with any flags applied).
    pub fn link_spec(&self) -> &crate::scenario::LinkSpec {
        &self.link.spec
    }

    /// The linked rig's URLs, when linked.
    pub fn link_urls(&self) -> Option<(&str, &str)> {
        self.live.link_urls()
    }

    /// Link to the tracker and robot of the Rig panel's URLs (the scenario's `[link]` table for
    /// the rest). On a bad URL the simulated run stays and the error is kept in `notice`.
    pub fn connect_link(&mut self) -> bool {
        let mut sc = self.loaded.scenario.clone();
        sc.link = self.link.spec.clone();
        sc.link.tracker = Some(self.link.tracker_url.trim().to_string());
        let robot = self.link.robot_url.trim();
        sc.link.robot = Some(if robot.is_empty() {
            self.link.tracker_url.trim().to_string()
        } else {
            robot.to_string()
        });
        self.connect_link_scenario(sc)
    }

    /// Link with `sc`'s `[link]` table (validated here).
    pub fn connect_link_scenario(&mut self, sc: Scenario) -> bool {
        let bad: Vec<String> = scenario::violations(&sc)
            .into_iter()
            .filter(|v| v.key.starts_with("link."))
            .map(|v| format!("`{}` {}", v.key, v.message))
            .collect();
        if !bad.is_empty() {
            self.notice = Some(format!("cannot link: {}", bad.join("; ")));
            return false;
        }
        self.replay = None;
        self.teaching.attempt = None;
        self.teaching.exercise_run = None;
        self.reset_simulated();
        self.link.spec = sc.link.clone();
        let journal = self
            .recording_dir()
            .map(|d| d.join(crate::link::JOURNAL_FILE));
        match LinkWorker::start(&sc, self.next_run.authority, journal.as_deref()) {
            Ok(rig) => {
                self.link.tracker_url = rig.tracker.clone();
                self.link.robot_url = rig.robot.clone();
                self.live = Box::new(LiveLinkedRun::new(rig, sc.target.deflection));
                self.set_collect_outbox(self.collect_outbox);
                self.teleop.autopilot = false;
                self.notice = None;
                true
            }
            Err(e) => {
                self.notice = Some(format!("cannot link: {e}"));
                false
            }
        }
    }

    /// Stop the robot, close the link and go back to a simulated run.
    pub fn disconnect_link(&mut self) {
        if self.is_linked() {
            self.reset_simulated();
        }
    }
}
