//! The typed commands a measurement sends (spec 6.3), each a transaction whose reply's data
//! are read by key and checked: a point's three numbers, one data line for one touch.

use std::sync::atomic::Ordering;

use nalgebra::Vector3;

use super::super::protocol::{Command, DataItems, Item};
use super::connection::Client;
use super::error::ClientError;
use super::lines::shorten;
use super::transaction::Reply;

impl Client {
    fn one_line<'a>(
        &self,
        reply: &'a Reply,
        command: &str,
        key: &str,
    ) -> Result<&'a [Item], ClientError> {
        reply
            .data
            .first()
            .map(Vec::as_slice)
            .ok_or_else(|| ClientError::MissingData {
                command: command.to_string(),
                key: format!("{key}(..)"),
                line: "(no data line)".into(),
            })
    }

    fn missing(&self, command: &str, key: &str, items: &[Item]) -> ClientError {
        let line = items
            .iter()
            .map(Item::to_string)
            .collect::<Vec<_>>()
            .join(", ");
        ClientError::MissingData {
            command: command.to_string(),
            key: format!("{key}(..)"),
            line: shorten(&line),
        }
    }

    pub(super) fn simple(&mut self, name: &str) -> Result<Reply, ClientError> {
        self.transact(&Command::new(name))
    }

    pub fn start_session(&mut self) -> Result<(), ClientError> {
        self.simple("StartSession").map(drop)
    }

    pub fn end_session(&mut self) -> Result<(), ClientError> {
        self.simple("EndSession").map(drop)
    }

    /// `GetDMEVersion()`: the version string, as `DMEVersion("1.4")`.
    pub fn dme_version(&mut self) -> Result<String, ClientError> {
        let reply = self.simple("GetDMEVersion")?;
        let cmd = self.last_command();
        let items = self.one_line(&reply, &cmd, "DMEVersion")?;
        items
            .text("DMEVersion")
            .map(str::to_string)
            .ok_or_else(|| self.missing(&cmd, "DMEVersion", items))
    }

    /// `GetMachineClass()`: `CartCMM` or `CartCMMWithRotaryTable`.
    pub fn machine_class(&mut self) -> Result<String, ClientError> {
        let reply = self.simple("GetMachineClass")?;
        let cmd = self.last_command();
        let items = self.one_line(&reply, &cmd, "GetMachineClass")?;
        items
            .text("GetMachineClass")
            .map(str::to_string)
            .ok_or_else(|| self.missing(&cmd, "GetMachineClass", items))
    }

    pub fn home(&mut self) -> Result<(), ClientError> {
        self.simple("Home").map(drop)
    }

    pub fn is_homed(&mut self) -> Result<bool, ClientError> {
        let reply = self.simple("IsHomed")?;
        let cmd = self.last_command();
        let items = self.one_line(&reply, &cmd, "IsHomed")?;
        items
            .number("IsHomed")
            .map(|x| x != 0.0)
            .ok_or_else(|| self.missing(&cmd, "IsHomed", items))
    }

    /// `EnumTools()`: one name a data line.
    pub fn enum_tools(&mut self) -> Result<Vec<String>, ClientError> {
        let reply = self.simple("EnumTools")?;
        Ok(reply
            .data
            .iter()
            .filter_map(|items| items.first().and_then(Item::as_text).map(str::to_string))
            .collect())
    }

    pub fn change_tool(&mut self, name: &str) -> Result<(), ClientError> {
        self.transact(&Command::with("ChangeTool", vec![Item::Str(name.into())]))
            .map(drop)
    }

    /// `OnPtMeasReport(key(), …)`.
    pub fn on_pt_meas_report(&mut self, keys: &[&str]) -> Result<(), ClientError> {
        let args = keys.iter().map(|k| Item::empty_call(k)).collect();
        self.transact(&Command::with("OnPtMeasReport", args))
            .map(drop)
    }

    /// `SetProp(path(value))`, e.g. `Tool.GoToPar.Speed`.
    pub fn set_prop(&mut self, path: &str, value: f64) -> Result<(), ClientError> {
        self.transact(&Command::with("SetProp", vec![Item::num_call(path, value)]))
            .map(drop)
    }

    fn xyz(p: &Vector3<f64>) -> Vec<Item> {
        vec![
            Item::num_call("X", p.x),
            Item::num_call("Y", p.y),
            Item::num_call("Z", p.z),
        ]
    }

    /// The point `X(..)`, `Y(..)`, `Z(..)` of a reply's data: each a number (a `X(nan)` is
    /// named as what it is, not as missing).
    fn point_of(&self, items: &[Item], cmd: &str) -> Result<Vector3<f64>, ClientError> {
        let get = |k: &str| match items.args_of(k) {
            None => Err(self.missing(cmd, k, items)),
            Some([Item::Number(x)]) => Ok(*x),
            Some(args) => Err(ClientError::BadData {
                command: cmd.to_string(),
                reason: format!(
                    "{k}({}) is not a number",
                    args.iter()
                        .map(Item::to_string)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                line: shorten(
                    &items
                        .iter()
                        .map(Item::to_string)
                        .collect::<Vec<_>>()
                        .join(", "),
                ),
            }),
        };
        Ok(Vector3::new(get("X")?, get("Y")?, get("Z")?))
    }

    /// `PtMeas(X, Y, Z, IJK)`: the reported point (after `OnPtMeasReport(X(), Y(), Z(), …)`).
    /// A reply of more than one data line is refused ([`ClientError::BadData`]): which of
    /// them is the touch cannot be told.
    pub fn pt_meas(
        &mut self,
        target: &Vector3<f64>,
        ijk: &Vector3<f64>,
    ) -> Result<Vector3<f64>, ClientError> {
        let mut args = Self::xyz(target);
        args.push(Item::call(
            "IJK",
            vec![
                Item::Number(ijk.x),
                Item::Number(ijk.y),
                Item::Number(ijk.z),
            ],
        ));
        let reply = self.transact(&Command::with("PtMeas", args))?;
        let cmd = self.last_command();
        if reply.data.len() > 1 {
            return Err(ClientError::BadData {
                command: cmd,
                reason: format!(
                    "{} data lines for one touch (the spec gives one)",
                    reply.data.len()
                ),
                line: shorten(
                    &reply
                        .data
                        .iter()
                        .map(|l| l.iter().map(Item::to_string).collect::<Vec<_>>().join(", "))
                        .collect::<Vec<_>>()
                        .join(" | "),
                ),
            });
        }
        let items = self.one_line(&reply, &cmd, "X")?;
        self.point_of(items, &cmd)
    }

    /// `GoTo(X, Y, Z)`.
    pub fn goto(&mut self, target: &Vector3<f64>) -> Result<(), ClientError> {
        self.transact(&Command::with("GoTo", Self::xyz(target)))
            .map(drop)
    }

    /// `Get(X(), Y(), Z())`: the active tool's position.
    pub fn position(&mut self) -> Result<Vector3<f64>, ClientError> {
        let args = ["X", "Y", "Z"].map(Item::empty_call).to_vec();
        let reply = self.transact(&Command::with("Get", args))?;
        let cmd = self.last_command();
        let items: Vec<Item> = reply.items().cloned().collect();
        self.point_of(&items, &cmd)
    }

    /// `GetErrStatusE()`: whether the server is in an error state.
    pub fn err_status(&mut self) -> Result<bool, ClientError> {
        let reply = self.simple("GetErrStatusE")?;
        let cmd = self.last_command();
        let items = self.one_line(&reply, &cmd, "ErrStatus")?;
        items
            .number("ErrStatus")
            .map(|x| x != 0.0)
            .ok_or_else(|| self.missing(&cmd, "ErrStatus", items))
    }

    /// `ClearAllErrors()`; also ends the client's own aborted state. A command given up
    /// before its end is stopped first with `AbortE()`, so that nothing the server may still
    /// be doing goes on after the errors are cleared.
    pub fn clear_all_errors(&mut self) -> Result<(), ClientError> {
        if self.unfinished.is_some() && !self.abort_pending() {
            self.abort()?;
        }
        let r = self.simple("ClearAllErrors").map(drop);
        if r.is_ok() {
            self.shared.abort_requested.store(false, Ordering::SeqCst);
        }
        r
    }
}
