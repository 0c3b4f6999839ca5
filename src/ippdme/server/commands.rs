//! Each command a session runs (spec 6.3): the tool changer, the point measurement and its
//! report, moves, positions and properties, with their arguments checked and the machine's
//! failures turned into the spec's errors.

// The other half of `impl Server`: the protocol state and its imports are this module's too.
use super::*;

impl<M: Machine> Server<M> {
    pub(super) fn run(&mut self, c: &Command, out: &mut Lines) -> Result<(), ServerError> {
        let data = |out: &mut Lines, items: Vec<Item>| out.push(ResponseKind::Data(items));
        let flag = |b: bool| Item::Number(if b { 1.0 } else { 0.0 });
        match c.name.as_str() {
            "StartSession" => {
                no_args(c)?;
                if self.state.in_session {
                    return Err(error(
                        PROTOCOL_ERROR,
                        "StartSession: a session is active (EndSession() first)",
                    ));
                }
                // Implicitly ClearAllErrors, and the default report (spec 6.3.1.1); the tool
                // and its parameters are the last session's.
                self.state.in_session = true;
                self.state.readiness = Readiness::Ready;
                self.state.report = DEFAULT_REPORT.to_vec();
            }
            "EndSession" => {
                no_args(c)?;
                self.state.in_session = false;
            }
            "GetDMEVersion" => {
                no_args(c)?;
                data(
                    out,
                    vec![Item::call("DMEVersion", vec![Item::Str("1.4".into())])],
                );
            }
            "GetMachineClass" => {
                no_args(c)?;
                data(
                    out,
                    vec![Item::call(
                        "GetMachineClass",
                        vec![Item::Name("CartCMM".into())],
                    )],
                );
            }
            "Home" => {
                no_args(c)?;
                self.state.user_enabled = false;
                self.machine
                    .home()
                    .map_err(|e| error(ERROR_DURING_HOME, format!("Home: {e}")))?;
                self.state.homed = true;
            }
            "IsHomed" => {
                no_args(c)?;
                data(
                    out,
                    vec![Item::call("IsHomed", vec![flag(self.state.homed)])],
                );
            }
            "EnableUser" | "DisableUser" => {
                no_args(c)?;
                self.state.user_enabled = c.name == "EnableUser";
            }
            "IsUserEnabled" => {
                no_args(c)?;
                data(
                    out,
                    vec![Item::call(
                        "IsUserEnabled",
                        vec![flag(self.state.user_enabled)],
                    )],
                );
            }
            "EnumTools" => {
                no_args(c)?;
                for t in &TOOLS {
                    data(out, vec![Item::Str(t.name.into())]);
                }
            }
            "ChangeTool" => self.change_tool(c)?,
            "OnPtMeasReport" => self.on_pt_meas_report(c)?,
            "PtMeas" => {
                let items = self.pt_meas(c)?;
                data(out, items);
            }
            "GoTo" => self.goto(c)?,
            "Get" => {
                let items = self.get(c)?;
                data(out, items);
            }
            "SetProp" => self.set_prop(c, out)?,
            "GetProp" | "GetPropE" => {
                let items = self.get_prop(c)?;
                data(out, items);
            }
            // Errors, their state and daemons: the other half of the table.
            _ => self.run_status(c, out)?,
        }
        Ok(())
    }

    /// The commands of the error state and of daemons (spec 6.3.1, 6.3.2.4), and the refusal
    /// of any command this server does not know.
    fn run_status(&mut self, c: &Command, out: &mut Lines) -> Result<(), ServerError> {
        let data = |out: &mut Lines, items: Vec<Item>| out.push(ResponseKind::Data(items));
        let flag = |b: bool| Item::Number(if b { 1.0 } else { 0.0 });
        match c.name.as_str() {
            "GetErrStatusE" => {
                no_args(c)?;
                data(
                    out,
                    vec![Item::call(
                        "ErrStatus",
                        vec![flag(self.state.readiness != Readiness::Ready)],
                    )],
                );
            }
            "GetXtdErrStatus" => {
                no_args(c)?;
                data(
                    out,
                    vec![Item::call(
                        "IsUserEnabled",
                        vec![flag(self.state.user_enabled)],
                    )],
                );
                data(
                    out,
                    vec![Item::call("IsHomed", vec![flag(self.state.homed)])],
                );
            }
            "ClearAllErrors" => {
                no_args(c)?;
                self.state.readiness = Readiness::Ready;
            }
            "AbortE" => {
                no_args(c)?;
                // Every command runs to its end before the next line is read, so nothing is
                // pending to abort; the server still waits for ClearAllErrors (6.3.1.5).
                self.state.readiness = Readiness::Aborted;
            }
            "GetErrorInfo" => {
                let code = match c.args.as_slice() {
                    [Item::Number(n)] if n.fract() == 0.0 && (0.0..=9999.0).contains(n) => {
                        *n as u16
                    }
                    _ => {
                        return Err(error(
                            INCORRECT_ARGUMENTS,
                            "GetErrorInfo: expected one error number, e.g. GetErrorInfo(1006)",
                        ));
                    }
                };
                let text = spec_error(code).map(|(_, t)| t).ok_or_else(|| {
                    error(
                        ARGUMENT_OUT_OF_RANGE,
                        format!("GetErrorInfo: {code:04} is no predefined error"),
                    )
                })?;
                data(out, vec![Item::Str(text.into())]);
            }
            "StopAllDaemons" => {
                no_args(c)?;
                out.push(ResponseKind::Error(error(
                    NO_DAEMONS_ARE_ACTIVE,
                    "StopAllDaemons: this server starts no daemons",
                )));
            }
            "StopDaemon" => {
                return Err(error(
                    DAEMON_DOES_NOT_EXIST,
                    "StopDaemon: this server starts no daemons",
                ));
            }
            other => {
                return Err(error(
                    UNSUPPORTED_COMMAND,
                    format!("{other}: not supported by this server"),
                ));
            }
        }
        Ok(())
    }

    pub(super) fn tool(&self) -> &'static ToolSpec {
        &TOOLS[self.state.tool]
    }

    pub(super) fn change_tool(&mut self, c: &Command) -> Result<(), ServerError> {
        let name = match c.args.as_slice() {
            [Item::Str(s)] => s.as_str(),
            _ => {
                return Err(error(
                    BAD_ARGUMENT,
                    "ChangeTool: expected one tool name in quotes, e.g. ChangeTool(\"Probe1\")",
                ));
            }
        };
        if RESERVED_TOOLS.contains(&name) {
            return Err(error(
                TOOL_NOT_DEFINED,
                format!("ChangeTool: {name} is reserved and cannot be made active"),
            ));
        }
        let k = TOOLS.iter().position(|t| t.name == name).ok_or_else(|| {
            error(
                TOOL_NOT_FOUND,
                format!(
                    "ChangeTool: no tool '{name}' (tools: {})",
                    TOOLS.map(|t| t.name).join(", ")
                ),
            )
        })?;
        self.state.user_enabled = false;
        // The new tool's actual values are its defaults (spec 6.3.6).
        reset_params(&mut self.state.params[k]);
        self.state.tool = k;
        Ok(())
    }

    pub(super) fn on_pt_meas_report(&mut self, c: &Command) -> Result<(), ServerError> {
        if c.args.is_empty() {
            return Err(error(
                BAD_PROPERTY,
                "OnPtMeasReport: the enumeration may not be empty",
            ));
        }
        let mut keys = Vec::with_capacity(c.args.len());
        for a in &c.args {
            let key = match a {
                Item::Call { name, args } if args.is_empty() => ReportKey::parse(name),
                _ => None,
            }
            .ok_or_else(|| {
                error(
                    BAD_PROPERTY,
                    format!(
                        "OnPtMeasReport: {a} is no report item (X(), Y(), Z(), IJK(), ER(), Q(), Tool.A(), Tool.B(), Tool.C())"
                    ),
                )
            })?;
            if keys.contains(&key) {
                return Err(error(
                    BAD_PROPERTY,
                    format!("OnPtMeasReport: {a} is asked for twice"),
                ));
            }
            keys.push(key);
        }
        self.state.report = keys;
        Ok(())
    }

    pub(super) fn require_homed(&self, method: &str) -> Result<(), ServerError> {
        if self.state.homed {
            Ok(())
        } else {
            Err(error(
                ILLEGAL_COMMAND,
                format!("{method}: the machine is not homed (Home() first)"),
            ))
        }
    }

    pub(super) fn pt_meas(&mut self, c: &Command) -> Result<Vec<Item>, ServerError> {
        self.require_homed("PtMeas")?;
        let tool = self.tool();
        if !tool.measures {
            return Err(error(
                ILLEGAL_COMMAND,
                format!(
                    "PtMeas: {} cannot measure (ChangeTool(\"Probe1\") first)",
                    tool.name
                ),
            ));
        }
        let args = axis_args(c, true)?;
        let here = self.machine.position();
        let target = axis_target("PtMeas", &args, &here)?;
        // Without IJK the probe comes from where it stands (spec 6.3.2.13).
        let direction = args.ijk.unwrap_or(here - target);
        let norm = direction.norm();
        if !(norm.is_finite() && norm > 1e-12) {
            return Err(error(
                VECTOR_HAS_NO_NORM,
                match args.ijk {
                    Some(_) => "PtMeas: IJK(0, 0, 0) gives no direction".to_string(),
                    None => "PtMeas: without IJK(..) the direction is from the target to the \
                             probe, which stands on the target"
                        .to_string(),
                },
            ));
        }
        let ijk = direction / norm;
        let p = &self.state.params[self.state.tool];
        let probing = Probing {
            target,
            ijk,
            approach_mm: p.approach.act,
            search_mm: p.search.act,
            retract_mm: p.retract.act,
        };
        self.state.user_enabled = false;
        let touched = self
            .machine
            .probe(&probing)
            .map_err(|e| machine_error("PtMeas", &probing, e))?;
        Ok(self
            .state
            .report
            .iter()
            .map(|k| {
                let v = match k {
                    ReportKey::X => vec![Item::Number(touched.x)],
                    ReportKey::Y => vec![Item::Number(touched.y)],
                    ReportKey::Z => vec![Item::Number(touched.z)],
                    ReportKey::Ijk => ijk.iter().map(|x| Item::Number(*x)).collect(),
                    ReportKey::Er => vec![Item::Number(tool.radius_mm)],
                    ReportKey::Q | ReportKey::ToolA | ReportKey::ToolB | ReportKey::ToolC => {
                        vec![Item::Number(0.0)]
                    }
                };
                Item::call(k.name(), v)
            })
            .collect())
    }

    pub(super) fn goto(&mut self, c: &Command) -> Result<(), ServerError> {
        self.require_homed("GoTo")?;
        let args = axis_args(c, false)?;
        let target = axis_target("GoTo", &args, &self.machine.position())?;
        self.state.user_enabled = false;
        self.machine.move_to(&target).map_err(|e| match e {
            MachineError::OutOfVolume { .. } => error(OUT_OF_MACHINE_VOLUME, format!("GoTo: {e}")),
            MachineError::SurfaceNotFound | MachineError::IllegalTouch => {
                error(ILLEGAL_TOUCH, format!("GoTo: {e}"))
            }
            MachineError::Failed(m) => error(ERROR_PROCESSING_METHOD, format!("GoTo: {m}")),
        })
    }

    pub(super) fn get(&mut self, c: &Command) -> Result<Vec<Item>, ServerError> {
        if c.args.is_empty() {
            return Err(error(
                INCORRECT_ARGUMENTS,
                "Get: expected one or more of X(), Y(), Z(), Tool.A(), Tool.B(), Tool.C()",
            ));
        }
        let here = self.machine.position();
        let mut items = Vec::with_capacity(c.args.len());
        let mut seen = Vec::new();
        for a in &c.args {
            let name = match a {
                Item::Call { name, args } if args.is_empty() => name.as_str(),
                _ => "",
            };
            let v = match name {
                "X" => here.x,
                "Y" => here.y,
                "Z" => here.z,
                // A fixed probe: no head angles.
                "Tool.A" | "Tool.B" | "Tool.C" => 0.0,
                _ => {
                    return Err(error(
                        BAD_PROPERTY,
                        format!(
                            "Get: {a} is not available (X(), Y(), Z(), Tool.A(), Tool.B(), Tool.C())"
                        ),
                    ));
                }
            };
            if seen.contains(&name) {
                return Err(error(BAD_PROPERTY, format!("Get: {a} is asked for twice")));
            }
            seen.push(name);
            items.push(Item::num_call(name, v));
        }
        Ok(items)
    }

    pub(super) fn set_prop(&mut self, c: &Command, out: &mut Lines) -> Result<(), ServerError> {
        if c.args.is_empty() {
            return Err(error(
                INCORRECT_ARGUMENTS,
                "SetProp: expected one or more properties, e.g. SetProp(Tool.GoToPar.Speed(50))",
            ));
        }
        // Every property is checked before any is set, so that a refused SetProp sets none.
        let mut sets = Vec::with_capacity(c.args.len());
        for a in &c.args {
            let (path, value) = match a {
                Item::Call { name, args } => match args.as_slice() {
                    [Item::Number(v)] => (name.as_str(), *v),
                    _ => {
                        return Err(error(
                            BAD_ARGUMENT,
                            format!("SetProp: {a} needs one number"),
                        ));
                    }
                },
                _ => return Err(error(BAD_PROPERTY, format!("SetProp: {a} is no property"))),
            };
            let mut params = self.state.params[self.state.tool];
            match params.lookup(path) {
                Some((_, Sub::Act)) => sets.push((path, value, a)),
                Some(_) => {
                    return Err(error(
                        BAD_PROPERTY,
                        format!("SetProp: {path} cannot be set; only the actual value (Act) can"),
                    ));
                }
                None => return Err(error(BAD_PROPERTY, format!("SetProp: no property {path}"))),
            }
        }
        let params = &mut self.state.params[self.state.tool];
        for (path, value, a) in sets {
            if let Some((p, _)) = params.lookup(path) {
                // Out of range: set to the nearer limit and warn (spec 6.3.6).
                let v = value.clamp(p.min, p.max);
                if v != value {
                    out.push(ResponseKind::Error(error(
                        ARGUMENT_OUT_OF_RANGE,
                        format!("SetProp: {a} is outside [{}, {}]; set to {v}", p.min, p.max),
                    )));
                }
                p.act = v;
            }
        }
        Ok(())
    }

    pub(super) fn get_prop(&mut self, c: &Command) -> Result<Vec<Item>, ServerError> {
        if c.args.is_empty() {
            return Err(error(
                INCORRECT_ARGUMENTS,
                format!(
                    "{}: expected one or more properties, e.g. {}(Tool.PtMeasPar.Speed())",
                    c.name, c.name
                ),
            ));
        }
        let mut params = self.state.params[self.state.tool];
        let mut items = Vec::with_capacity(c.args.len());
        for a in &c.args {
            let found = match a {
                Item::Call { name, args } if args.is_empty() => {
                    params.lookup(name).map(|(p, sub)| (name.as_str(), *p, sub))
                }
                _ => None,
            };
            let Some((name, p, sub)) = found else {
                return Err(error(BAD_PROPERTY, format!("{}: no property {a}", c.name)));
            };
            let v = match sub {
                Sub::Act => p.act,
                Sub::Min => p.min,
                Sub::Max => p.max,
                Sub::Def => p.def,
            };
            items.push(Item::num_call(name, v));
        }
        Ok(items)
    }
}

fn no_args(c: &Command) -> Result<(), ServerError> {
    if c.args.is_empty() {
        Ok(())
    } else {
        Err(error(
            INCORRECT_ARGUMENTS,
            format!("{}: takes no arguments", c.name),
        ))
    }
}

/// The arguments of `GoTo` and `PtMeas`.
struct AxisArgs {
    xyz: [Option<f64>; 3],
    ijk: Option<Vector3<f64>>,
}

fn axis_args(c: &Command, ijk_allowed: bool) -> Result<AxisArgs, ServerError> {
    let method = c.name.as_str();
    let mut out = AxisArgs {
        xyz: [None; 3],
        ijk: None,
    };
    for a in &c.args {
        let (name, args) = match a {
            Item::Call { name, args } => (name.as_str(), args.as_slice()),
            _ => {
                return Err(error(
                    ARGUMENT_NOT_RECOGNIZED,
                    format!("{method}: {a} is no axis argument"),
                ));
            }
        };
        let twice = || {
            error(
                INCORRECT_ARGUMENTS,
                format!("{method}: {name} is given twice"),
            )
        };
        match name {
            "X" | "Y" | "Z" => {
                let i = match name {
                    "X" => 0,
                    "Y" => 1,
                    _ => 2,
                };
                let [Item::Number(v)] = args else {
                    return Err(error(
                        BAD_ARGUMENT,
                        format!("{method}: {a} needs one number (mm)"),
                    ));
                };
                if out.xyz[i].replace(*v).is_some() {
                    return Err(twice());
                }
            }
            "IJK" if ijk_allowed => {
                let v = match args {
                    [Item::Number(i), Item::Number(j), Item::Number(k)] => Vector3::new(*i, *j, *k),
                    _ => {
                        return Err(error(
                            BAD_ARGUMENT,
                            format!("{method}: {a} needs three numbers"),
                        ));
                    }
                };
                if out.ijk.replace(v).is_some() {
                    return Err(twice());
                }
            }
            "Tool.A" | "Tool.B" | "Tool.C" | "R" => {
                return Err(error(
                    ARGUMENT_NOT_SUPPORTED,
                    format!("{method}: {a}: this machine has a fixed probe and no rotary table"),
                ));
            }
            _ => {
                return Err(error(
                    ARGUMENT_NOT_RECOGNIZED,
                    format!(
                        "{method}: {a} is not one of X(..), Y(..), Z(..){}",
                        if ijk_allowed { ", IJK(..)" } else { "" }
                    ),
                ));
            }
        }
    }
    Ok(out)
}

/// Where a `GoTo` or `PtMeas` goes: the axes it names, the others where the tool stands
/// (spec 6.3.2.12–13); naming none is refused.
fn axis_target(
    method: &str,
    args: &AxisArgs,
    here: &Vector3<f64>,
) -> Result<Vector3<f64>, ServerError> {
    if args.xyz.iter().all(Option::is_none) {
        return Err(error(
            INCORRECT_ARGUMENTS,
            format!("{method}: at least one of X(..), Y(..), Z(..) is needed"),
        ));
    }
    Ok(Vector3::from_fn(|i, _| args.xyz[i].unwrap_or(here[i])))
}

fn machine_error(method: &str, p: &Probing, e: MachineError) -> ServerError {
    let at = |v: &Vector3<f64>| format!("({:.3}, {:.3}, {:.3})", v.x, v.y, v.z);
    match e {
        MachineError::SurfaceNotFound => error(
            SURFACE_NOT_FOUND,
            format!(
                "{method}: nothing touched from {} to {} (target {}, approach {} mm, search {} mm)",
                at(&p.approach_point()),
                at(&p.search_end()),
                at(&p.target),
                p.approach_mm,
                p.search_mm
            ),
        ),
        MachineError::IllegalTouch => error(
            ILLEGAL_TOUCH,
            format!(
                "{method}: the approach point {} lies inside material",
                at(&p.approach_point())
            ),
        ),
        MachineError::OutOfVolume { .. } => error(OUT_OF_MACHINE_VOLUME, format!("{method}: {e}")),
        MachineError::Failed(m) => error(ERROR_PROCESSING_METHOD, format!("{method}: {m}")),
    }
}
