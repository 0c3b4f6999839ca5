//! LinuxCNC itself (Debian's `linuxcnc-uspace`), headless: its own hexapod sample config made
//! to run without a screen, started with hexcal's driver (`tests/fixtures/linuxcnc/drive.py`)
//! as its display program, and MDI lines sent to it over the driver's socket. One LinuxCNC
//! runs at a time on a machine (it keeps `/tmp/linuxcnc.lock`), so [`LinuxCnc::start`] holds a
//! lock for the life of the instance.

use std::io::{BufRead, BufReader, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Where Debian's package puts the hexapod sample.
pub const SAMPLE: &str =
    "/usr/share/doc/linuxcnc/examples/sample-configs/sim/axis/vismach/hexapod-sim";
/// The driver and its one-shot client.
pub const DRIVE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/linuxcnc/drive.py"
);
pub const SEND: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/linuxcnc/send.py"
);
/// LinuxCNC's Python modules are the system Python's.
pub const PYTHON: &str = "/usr/bin/python3";

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Why LinuxCNC cannot run here, or `None` when it can.
pub fn missing() -> Option<String> {
    if !Path::new(SAMPLE).join("hexapod.ini").is_file() {
        return Some(format!(
            "LinuxCNC's hexapod sample is not at {SAMPLE} (apt install --no-install-recommends linuxcnc-uspace)"
        ));
    }
    let python = Command::new(PYTHON)
        .args(["-c", "import linuxcnc, hal"])
        .output();
    match python {
        Ok(o) if o.status.success() => None,
        _ => Some(format!(
            "{PYTHON} cannot import LinuxCNC's linuxcnc and hal modules"
        )),
    }
}

/// Copies LinuxCNC's hexapod sample into `dest` and makes it run without a screen: the
/// driver as its display, no PyVCP panel, no Vismach window, no manual tool change dialog.
/// Every other line is the sample's. Returns the INI's path.
pub fn headless_sample(dest: &Path) -> PathBuf {
    copy_dir(Path::new(SAMPLE), dest);
    let ini = dest.join("hexapod.ini");
    let text = std::fs::read_to_string(&ini).expect("the sample's INI");
    let text = text
        .replace("DISPLAY = axis", &format!("DISPLAY = {DRIVE}"))
        .replace("PYVCP = hexapod.xml\n", "")
        .replace("HALCMD  = loadusr -W hexagui\n", "")
        .replace("POSTGUI_HALFILE = hexapod_postgui.hal\n", "")
        .replace(
            "HALFILE = LIB:basic_sim.tcl",
            "HALFILE = LIB:basic_sim.tcl -no_use_hal_manualtoolchange",
        );
    assert!(
        text.contains(DRIVE),
        "the sample's [DISPLAY] changed: {text}"
    );
    std::fs::write(&ini, text).expect("write the headless INI");
    ini
}

pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("make the copy's folder");
    for entry in std::fs::read_dir(from).expect("list the folder") {
        let entry = entry.expect("entry");
        let target = to.join(entry.file_name());
        if entry.file_type().expect("file type").is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).expect("copy");
        }
    }
}

/// A running LinuxCNC with the driver up (homed, in teleop).
pub struct LinuxCnc {
    child: Child,
    socket: PathBuf,
    log: PathBuf,
    _one: MutexGuard<'static, ()>,
}

/// The joints as the driver reports them (machine units).
#[derive(Debug, Clone)]
pub struct Joints {
    pub pos_cmd: [f64; 6],
    pub pos_fb: [f64; 6],
    pub motor_pos_cmd: [f64; 6],
    pub home_motor_pos_cmd: [f64; 6],
    /// X Y Z A B C of LinuxCNC's forward kinematics.
    pub position: [f64; 6],
}

fn six(v: &serde_json::Value, key: &str) -> Result<[f64; 6], String> {
    let a = v[key].as_array().ok_or(format!("no {key} in {v}"))?;
    let n: Vec<f64> = a.iter().filter_map(serde_json::Value::as_f64).collect();
    n.try_into()
        .map_err(|_| format!("{key} is not 6 numbers: {v}"))
}

impl LinuxCnc {
    /// Starts LinuxCNC on `ini` (its [DISPLAY]DISPLAY the driver) in the INI's folder, with
    /// `env` for the driver, and waits until the driver serves (homed).
    pub fn start(ini: &Path, work: &Path, env: &[(&str, String)]) -> Result<LinuxCnc, String> {
        let one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
        let socket = work.join("drive.sock");
        let log = work.join("drive.log");
        let _ = std::fs::remove_file(&socket);
        let mut c = Command::new("linuxcnc");
        c.arg(ini)
            .current_dir(ini.parent().unwrap_or(Path::new(".")))
            .env("HEXCAL_LCNC_SOCKET", &socket)
            .env("HEXCAL_LCNC_LOG", &log)
            // The realtime part binds its socket as that other user, who cannot enter a
            // private temporary folder.
            .env(
                "RTAPI_FIFO_PATH",
                std::env::temp_dir().join(format!("hexcal-rtapi-{}", std::process::id())),
            )
            // A screen would bring up Tk dialogs instead of messages.
            .env_remove("DISPLAY")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        // LinuxCNC refuses to run its realtime part as root unless told which user to drop to.
        if std::env::var("USER").is_ok_and(|u| u == "root") || is_root() {
            c.env("RTAPI_UID", "65534");
        }
        for (k, v) in env {
            c.env(k, v);
        }
        let mut child = c
            .spawn()
            .map_err(|e| format!("cannot start linuxcnc: {e}"))?;
        let start = Instant::now();
        while !socket.exists() {
            if let Ok(Some(status)) = child.try_wait() {
                return Err(format!(
                    "linuxcnc ended ({status}) before the driver served; its log: {}",
                    std::fs::read_to_string(&log).unwrap_or_default()
                ));
            }
            if start.elapsed() > Duration::from_secs(120) {
                let _ = child.kill();
                return Err(format!(
                    "the driver did not serve within 120 s; its log: {}",
                    std::fs::read_to_string(&log).unwrap_or_default()
                ));
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        Ok(LinuxCnc {
            child,
            socket,
            log,
            _one: one,
        })
    }

    pub fn socket(&self) -> &Path {
        &self.socket
    }

    fn request(&self, line: &str) -> Result<serde_json::Value, String> {
        let mut s = UnixStream::connect(&self.socket).map_err(|e| format!("connect: {e}"))?;
        s.set_read_timeout(Some(Duration::from_secs(120)))
            .map_err(|e| e.to_string())?;
        writeln!(s, "{line}").map_err(|e| e.to_string())?;
        let mut reply = String::new();
        BufReader::new(s)
            .read_line(&mut reply)
            .map_err(|e| format!("{e}; the driver's log: {}", self.log_text()))?;
        serde_json::from_str(&reply).map_err(|e| format!("{e} in '{reply}'"))
    }

    /// Runs one MDI line and returns the joints once they have settled.
    pub fn mdi(&self, line: &str) -> Result<Joints, String> {
        let v = self.request(line)?;
        if let Some(e) = v["error"].as_str() {
            return Err(format!("LinuxCNC refused '{line}': {e}"));
        }
        Ok(Joints {
            pos_cmd: six(&v, "pos_cmd")?,
            pos_fb: six(&v, "pos_fb")?,
            motor_pos_cmd: six(&v, "motor_pos_cmd")?,
            home_motor_pos_cmd: six(&v, "home_motor_pos_cmd")?,
            position: six(&v, "position")?,
        })
    }

    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

impl Drop for LinuxCnc {
    fn drop(&mut self) {
        let _ = self.request("quit");
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(60) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
