//! The Measure tab's jobs on the session: connect, change tool, the base, the next pose and
//! the rest of the plan, the move command, clear, disconnect and the end on exit; Abort;
//! and polling their outcomes into the record, the pose lines and the notes.

// The state's own imports and private types are this module's too: it is the other half
// of `impl MeasureState`.
use super::*;

impl MeasureState {
    /// Connects and opens the session on a helper thread. A base measured through the same
    /// address before (the connection was lost) is kept; another address starts a new run.
    pub fn connect(
        &mut self,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> Result<(), WorkbenchError> {
        self.idle()?;
        if self.connected() {
            return Err(WorkbenchError::needs("a session is open: disconnect first"));
        }
        let address = self.address.trim().to_string();
        if address.is_empty() {
            return Err(WorkbenchError::needs(format!(
                "give the server's address as host:port, e.g. {DEFAULT_ADDRESS}"
            )));
        }
        let timeout = self.timeout()?;
        if self.record_address.as_deref() != Some(address.as_str()) {
            self.new_run();
            // A probe named by another server may not exist on this one.
            self.tool = None;
        }
        let base = self.record.base.clone();
        let (tool, setup) = (self.tool.clone(), self.setup);
        let activity = Activity::Connecting(address.clone());
        let job = Job::spawn(activity.describe(), 0, wake, move |p| {
            match LiveSession::open(&address, tool.as_deref(), setup, timeout) {
                Ok(mut s) => {
                    if p.cancelled() {
                        // Aborted while it connected: end the session it opened.
                        let _ = s.close();
                        return Err(WorkbenchError::Cancelled {
                            what: format!("connecting to {address}"),
                        });
                    }
                    if let Some(b) = base {
                        s.set_base(b);
                    }
                    Ok(Finished {
                        transcript: last_lines(&s),
                        session: SessionBack::Back(Box::new(s)),
                        outcome: Ok(Done::Connected),
                    })
                }
                Err(e) => Ok(Finished {
                    session: SessionBack::Gone,
                    transcript: Vec::new(),
                    outcome: Err(Failure::of(&e)),
                }),
            }
        });
        self.record_address = Some(self.address.trim().to_string());
        self.job = Some((activity, job));
        Ok(())
    }

    /// Forgets the base and the poses of the run before (the document keeps its set).
    fn new_run(&mut self) {
        self.record = LiveRecord::default();
        self.record_address = None;
        self.prediction = None;
        self.lines.clear();
        self.touched.clear();
        self.next = self.first_to_do(0);
        self.generation += 1;
    }

    /// Probes with another tool. The session has no `ChangeTool` of its own after it is
    /// open: it is ended and opened again with the tool, the base kept.
    pub fn change_tool(
        &mut self,
        tool: String,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> Result<(), WorkbenchError> {
        self.ready_to_probe()?;
        let timeout = self.timeout()?;
        let Some(session) = self.session.take() else {
            return Err(WorkbenchError::needs("connect first"));
        };
        let address = session.info.address.clone();
        let setup = self.setup;
        let activity = Activity::ChangingTool(tool.clone());
        let job = Job::spawn(activity.describe(), 0, wake, move |_| {
            let base = session.base().cloned();
            let _ = session.close();
            Ok(
                match LiveSession::open(&address, Some(&tool), setup, timeout) {
                    Ok(mut s) => {
                        if let Some(b) = base {
                            s.set_base(b);
                        }
                        Finished {
                            transcript: last_lines(&s),
                            session: SessionBack::Back(Box::new(s)),
                            outcome: Ok(Done::Connected),
                        }
                    }
                    Err(e) => Finished {
                        session: SessionBack::Gone,
                        transcript: Vec::new(),
                        outcome: Err(Failure::of(&e)),
                    },
                },
            )
        });
        self.tool = None;
        self.job = Some((activity, job));
        Ok(())
    }

    /// Runs `work` on the session on a helper thread, its events sent back over a channel
    /// (and counted as the job's progress).
    fn spawn_on_session(
        &mut self,
        activity: Activity,
        total: usize,
        wake: impl Fn() + Send + Sync + 'static,
        work: impl FnOnce(&mut LiveSession, &mut dyn FnMut(&LiveEvent)) -> Result<Done, LiveError>
        + Send
        + 'static,
    ) -> Result<(), WorkbenchError> {
        let Some(mut session) = self.session.take() else {
            return Err(WorkbenchError::needs("connect first"));
        };
        let (tx, rx) = channel();
        self.events = Some(rx);
        let job = Job::spawn(activity.describe(), total, wake, move |p| {
            let mut on_event = |e: &LiveEvent| {
                // The event first, then the progress, whose report wakes the UI.
                let _ = tx.send(e.clone());
                if let LiveEvent::Touched { index, of, .. } = e {
                    p.status(format!("point {index} of {of}"));
                    p.set(*index);
                }
            };
            let outcome = work(&mut session, &mut on_event).map_err(|e| {
                let f = Failure::of(&e);
                if !f.usable {
                    // The conversation cannot go on, but the link may still carry the
                    // commands that end the session (AbortE, ClearAllErrors, EndSession).
                    session.close_after(&e);
                }
                f
            });
            let transcript = last_lines(&session);
            let session = match &outcome {
                Err(f) if !f.usable => SessionBack::Gone,
                _ => SessionBack::Back(Box::new(session)),
            };
            Ok(Finished {
                session,
                transcript,
                outcome,
            })
        });
        self.job = Some((activity, job));
        Ok(())
    }

    fn points_per_plate(&self) -> usize {
        self.setup.points_per_plane + 2 * self.setup.points_per_circle
    }

    /// Probes the base plate where the set-up puts it; its frame is `mcs_from_base` from
    /// then on. The workbench fixes the prediction model with it.
    pub fn measure_base(
        &mut self,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> Result<(), WorkbenchError> {
        self.ready_to_probe()?;
        self.touched.clear();
        self.generation += 1;
        let total = self.points_per_plate();
        self.spawn_on_session(Activity::Base, total, wake, |s, on_event| {
            s.measure_base(on_event).map(|b| Done::Base(b.clone()))
        })
    }

    /// Probes the next pose of the plan where the prediction model puts the platform for its
    /// commanded legs (the robot must be there).
    pub fn measure_next(
        &mut self,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> Result<(), WorkbenchError> {
        self.ready_to_probe()?;
        let Some(pose) = self.next_pose().cloned() else {
            return Err(WorkbenchError::needs(if self.plan.is_empty() {
                "choose a plan first (a file, or the Analysis planner's poses)"
            } else {
                "every pose of the plan is measured"
            }));
        };
        if self.record.base.is_none() {
            return Err(WorkbenchError::needs("measure the base first"));
        }
        let Some(prediction) = self.prediction.clone() else {
            return Err(WorkbenchError::needs(
                "open a robot first: it predicts where the platform is",
            ));
        };
        let index = self.next;
        self.touched.retain(|t| t.stage == Stage::Base);
        self.generation += 1;
        let total = self.points_per_plate();
        self.spawn_on_session(
            Activity::Pose(pose.id.clone()),
            total,
            wake,
            move |s, on_event| {
                s.measure_pose(&pose.id, &pose.legs, &prediction.robot, on_event)
                    .map(|outcome| Done::Pose { index, outcome })
            },
        )
    }

    /// "Measure the rest": moves to the next pose and measures it, then the next, until every
    /// pose of the plan is measured, a step fails or Abort is pressed.
    pub fn measure_rest(
        &mut self,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> Result<(), WorkbenchError> {
        self.ready_to_probe()?;
        if self.record.base.is_none() {
            return Err(WorkbenchError::needs("measure the base first"));
        }
        self.run_move(wake)?;
        self.measuring_rest = true;
        Ok(())
    }

    /// Runs the move command for the next pose on a helper thread (Abort kills it).
    pub fn run_move(
        &mut self,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> Result<(), WorkbenchError> {
        self.idle()?;
        let Some(pose) = self.next_pose().cloned() else {
            return Err(WorkbenchError::needs(
                "no pose to move to: choose a plan first",
            ));
        };
        let template = match self.move_template() {
            Some(Ok(t)) => t,
            Some(Err(e)) => return Err(WorkbenchError::needs(e.to_string())),
            None => {
                return Err(WorkbenchError::needs(
                    "give a move command first ({pose} and {l1} … {l6} are filled in)",
                ));
            }
        };
        // The model may have changed since the plan was checked (identified, or another
        // set-up): the pose is checked again before the robot is sent there.
        if let Some(prediction) = &self.prediction {
            let robot = &prediction.robot;
            let mut why = crate::measure::plan::pose_problem(&pose, robot, &self.setup);
            // Given the pose, the controller goes along the straight line from where the
            // plan's previous pose left it (home before the first).
            if why.is_none()
                && template.commands_pose()
                && let Some(to) = pose.target
            {
                let from = self.next.checked_sub(1).and_then(|i| self.plan.get(i));
                let from_pose = from.and_then(|p| p.target).unwrap_or(robot.home);
                why =
                    crate::measure::plan::straight_move_problem(&from_pose, &to, robot).map(|w| {
                        match from {
                            Some(p) => format!("from pose {}, {w}", p.id),
                            None => format!("from home, {w}"),
                        }
                    });
            }
            if let Some(why) = why {
                return Err(WorkbenchError::needs(format!(
                    "pose {}: {why}; the robot was not moved",
                    pose.id
                )));
            }
        }
        let activity = Activity::Moving(pose.id.clone());
        let job = Job::spawn(activity.describe(), 0, wake, move |p| {
            let line = template.line(&pose.move_values());
            eprintln!("pose {}: running the move command '{line}'", pose.id);
            let outcome = run_move_command(&template, &pose, p).map(|()| Done::Moved(pose.id));
            Ok(Finished {
                session: SessionBack::Untouched,
                transcript: Vec::new(),
                outcome,
            })
        });
        self.job = Some((activity, job));
        Ok(())
    }

    /// `ClearAllErrors()`: the session goes on after a server error or an abort.
    pub fn clear_errors(
        &mut self,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> Result<(), WorkbenchError> {
        self.idle()?;
        self.spawn_on_session(Activity::Clearing, 0, wake, |s, _| {
            s.clear_errors().map(|()| Done::Cleared)
        })
    }

    /// Ends the session (`ClearAllErrors()` first when the server is in its error state,
    /// then `EndSession()`). What was measured stays.
    pub fn disconnect(
        &mut self,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> Result<(), WorkbenchError> {
        self.idle()?;
        let Some(session) = self.session.take() else {
            return Err(WorkbenchError::needs("no session is open"));
        };
        let job = Job::spawn(Activity::Disconnecting.describe(), 0, wake, move |_| {
            let transcript = last_lines(&session);
            Ok(Finished {
                session: SessionBack::Gone,
                transcript,
                outcome: session
                    .close()
                    .map(|()| Done::Closed)
                    .map_err(|e| Failure::of(&e)),
            })
        });
        self.job = Some((Activity::Disconnecting, job));
        Ok(())
    }

    /// When the window closes: stops what runs (`AbortE()`), and ends an idle session
    /// (`EndSession()`) so the CMM is left ready for its next client. A silent server gets
    /// [`EXIT_WAIT`], not the session's timeout, so it cannot hold the window open.
    pub fn end_on_exit(&mut self) {
        if self.job.is_some() {
            self.abort();
        }
        let Some(session) = self.session.take() else {
            return;
        };
        self.drop_session();
        let (done, ended) = channel();
        std::thread::spawn(move || {
            let _ = done.send(session.close());
        });
        if let Ok(Err(e)) = ended.recv_timeout(EXIT_WAIT) {
            eprintln!("ending the CMM session: {e}");
        }
    }

    /// Stops what runs: `AbortE()` to the server while a plate is probed, a kill of the
    /// move command, or a connection given up once the server answers. Returns what was
    /// done, for the status bar.
    pub fn abort(&mut self) -> Option<String> {
        let (activity, job) = self.job.as_ref()?;
        job.cancel();
        if activity.probing() {
            let handle = self.abort.as_ref()?;
            return Some(match handle.abort() {
                Ok(()) => format!("Sent AbortE() while {}", activity.describe()),
                Err(e) => format!("Could not send AbortE(): {e}"),
            });
        }
        Some(format!("Stopping {}", activity.describe()))
    }

    /// Takes the events and, once there is one, the job's result. Call each frame.
    pub fn poll(&mut self) -> MeasurePoll {
        let mut out = MeasurePoll::default();
        self.drain_events(&mut out);
        let Some(result) = self.job.as_ref().and_then(|(_, j)| j.poll()) else {
            return out;
        };
        if let Some((activity, _)) = self.job.take() {
            self.finish(activity, result, &mut out);
        }
        out
    }

    /// Waits for the running job and takes its result (tests and scripted runs).
    pub fn wait(&mut self) -> MeasurePoll {
        let mut out = MeasurePoll::default();
        if let Some((activity, job)) = self.job.take() {
            let result = job.wait();
            self.finish(activity, result, &mut out);
        }
        out
    }

    fn drain_events(&mut self, out: &mut MeasurePoll) {
        let Some(rx) = &self.events else { return };
        for e in rx.try_iter() {
            if let Some(text) = e.describe() {
                eprintln!("{text}");
                out.notes.push(Note::Warning(text));
            }
            match e {
                LiveEvent::Touched {
                    stage, role, point, ..
                } => {
                    self.touched.push(TouchedPoint {
                        stage,
                        role,
                        mcs: point,
                    });
                    self.generation += 1;
                }
                LiveEvent::Retrying { .. } => {}
            }
        }
    }

    fn finish(
        &mut self,
        activity: Activity,
        result: Result<Finished, WorkbenchError>,
        out: &mut MeasurePoll,
    ) {
        // Every event was sent before the result: take the last ones.
        self.drain_events(out);
        self.events = None;
        self.generation += 1;
        let finished = match result {
            Ok(f) => f,
            Err(e) => {
                self.measuring_rest = false;
                // A connection given up, or a worker that stopped with the session.
                if !matches!(activity, Activity::Moving(_)) {
                    self.drop_session();
                }
                let text = e.to_string();
                eprintln!("{text}");
                out.notes.push(if e.is_cancelled() {
                    Note::Info(capitalised(&text))
                } else {
                    Note::Error(text)
                });
                return;
            }
        };
        match finished.session {
            SessionBack::Untouched => {}
            SessionBack::Back(s) => {
                self.info = Some(s.info.clone());
                self.abort = Some(s.abort_handle());
                self.session = Some(*s);
            }
            SessionBack::Gone => self.drop_session(),
        }
        if !finished.transcript.is_empty() {
            self.transcript = finished.transcript;
        }
        match finished.outcome {
            Ok(done) => {
                if !matches!(done, Done::Moved(_)) {
                    self.failure = None;
                }
                let step = match &done {
                    Done::Moved(_) => Some(Step::Measure),
                    Done::Pose { .. } => Some(Step::Move),
                    _ => None,
                };
                self.done(done, out);
                if self.measuring_rest {
                    out.step = step.filter(|s| *s == Step::Measure || self.next_pose().is_some());
                    if out.step.is_none() {
                        self.measuring_rest = false;
                        let n = self.record.poses.len();
                        out.notes.push(Note::Info(format!(
                            "Measured the rest of the plan: {n} pose{} in all",
                            if n == 1 { "" } else { "s" }
                        )));
                    }
                }
            }
            Err(mut f) => {
                self.measuring_rest = false;
                if !self.connected() {
                    f.usable = false;
                }
                eprintln!("{}: {}", activity.describe(), f.text);
                out.notes.push(if f.aborted {
                    Note::Info(capitalised(&f.text))
                } else {
                    Note::Error(capitalised(&f.text))
                });
                self.failure = Some(f);
            }
        }
    }

    fn drop_session(&mut self) {
        self.session = None;
        self.info = None;
        self.abort = None;
    }

    fn done(&mut self, done: Done, out: &mut MeasurePoll) {
        let mut note = |text: String| {
            eprintln!("{text}");
            out.notes.push(Note::Info(text));
        };
        match done {
            Done::Connected => {
                if let Some(info) = &self.info {
                    self.tool = Some(info.tool.clone());
                    note(format!("Connected to {}", info.describe()));
                }
            }
            Done::Base(base) => {
                note(format!("Base: {}", base.describe()));
                self.record.base = Some(base);
            }
            Done::Pose { index, outcome } => {
                let line = outcome.describe();
                match outcome {
                    PoseOutcome::Measured(p) => {
                        note(format!("Pose {}: {line}", p.id));
                        let recorded = RecordedPose {
                            target: self.plan.get(index).and_then(|planned| planned.target),
                            ..RecordedPose::from(p.as_ref())
                        };
                        match self.record.poses.iter_mut().find(|r| r.id == recorded.id) {
                            Some(r) => *r = recorded,
                            None => self.record.poses.push(recorded),
                        }
                        self.set_line(p.id.clone(), PoseResult::Measured(line));
                        out.poses_changed = true;
                    }
                    PoseOutcome::LeftOut { id, .. } => {
                        let text = format!("Pose {id} {line}");
                        eprintln!("{text}");
                        out.notes.push(Note::Warning(text));
                        self.set_line(id, PoseResult::LeftOut(line));
                    }
                }
                self.next = self.first_to_do(index + 1);
            }
            Done::Moved(id) => note(format!("Moved the robot to pose {id}")),
            Done::Cleared => note("Cleared the server's errors (ClearAllErrors)".into()),
            Done::Closed => note("Ended the session".into()),
        }
    }

    fn set_line(&mut self, id: PoseId, result: PoseResult) {
        self.lines.retain(|l| l.id != id);
        self.lines.push(PoseLine { id, result });
    }
}
