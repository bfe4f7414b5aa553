//! Runs the `satrender` binary as a subprocess with bounded time and memory.
//!
//! Memory: the child runs under `prlimit --as=BYTES` (util-linux), so an allocation
//! driven by a hostile header fails inside the child (Rust aborts with "memory
//! allocation failed", which the harness reports as a signal) instead of taking the
//! machine down. Time: the harness kills the child after the case's bound.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Address-space limit for one child, bytes. Embree/TBB and rayon reserve virtual
/// memory generously, so this is a ceiling on runaway allocation, not a tight budget.
/// Override with `SATRENDER_TEST_AS_LIMIT` (bytes).
pub fn address_space_limit() -> u64 {
    std::env::var("SATRENDER_TEST_AS_LIMIT").ok().and_then(|v| v.parse().ok()).unwrap_or(4 << 30)
}

/// What one run did.
#[derive(Debug)]
pub struct Outcome {
    /// The command line, for messages.
    pub command: String,
    /// Exit code, when it exited.
    pub code: Option<i32>,
    /// Terminating signal, when killed (including by the harness on timeout).
    pub signal: Option<i32>,
    /// Whether the harness killed it for running too long.
    pub timed_out: bool,
    /// Wall-clock time.
    pub elapsed: Duration,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

impl Outcome {
    /// Whether it exited by itself with status 0.
    pub fn success(&self) -> bool {
        self.code == Some(0)
    }

    /// A one-paragraph description for assertion messages.
    pub fn describe(&self) -> String {
        let tail = |s: &str| {
            let s = s.trim_end();
            let cut = s.len().saturating_sub(2000);
            let start = (cut..=s.len()).find(|&i| s.is_char_boundary(i)).unwrap_or(s.len());
            s[start..].to_string()
        };
        format!(
            "command: {}\nexit code: {:?}, signal: {:?}, timed out: {}, {:.2} s\n--- stderr (tail) ---\n{}\n--- stdout (tail) ---\n{}",
            self.command,
            self.code,
            self.signal,
            self.timed_out,
            self.elapsed.as_secs_f64(),
            tail(&self.stderr),
            tail(&self.stdout)
        )
    }
}

/// Path of the binary under test.
pub fn satrender() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_satrender"))
}

/// Whether `prlimit` is usable here (checked once).
fn have_prlimit() -> bool {
    static HAVE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *HAVE.get_or_init(|| {
        Command::new("prlimit")
            .args(["--as=1073741824", "--", "true"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .map(|s| s.success())
            .unwrap_or(false)
    })
}

/// The command that runs `satrender args...` under the memory limit, in `cwd`.
pub fn command(args: &[&str], cwd: &Path) -> Command {
    let mut cmd = if have_prlimit() {
        let mut c = Command::new("prlimit");
        c.arg(format!("--as={}", address_space_limit())).arg("--").arg(satrender());
        c
    } else {
        Command::new(satrender())
    };
    cmd.args(args).current_dir(cwd);
    // No colour codes or progress bars in captured output.
    cmd.env("NO_COLOR", "1").env_remove("RUST_BACKTRACE");
    cmd
}

/// A started child whose output is being collected.
pub struct Running {
    description: String,
    child: std::process::Child,
    start: Instant,
    out: std::thread::JoinHandle<String>,
    err: std::thread::JoinHandle<String>,
}

/// Starts `cmd` with captured output.
pub fn spawn(mut cmd: Command) -> Running {
    let description = format!("{cmd:?}");
    cmd.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    let start = Instant::now();
    let mut child = match cmd.spawn() {
        Ok(c) => c,
        Err(e) => panic!("cannot start {description}: {e}"),
    };
    let reader = |pipe: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            if let Some(mut p) = pipe {
                // Keep at most 4 MiB: a flood of warnings is itself a finding and the
                // test checks the size separately.
                let _ = p.by_ref().take(4 << 20).read_to_end(&mut buf);
                let _ = std::io::copy(&mut p, &mut std::io::sink());
            }
            String::from_utf8_lossy(&buf).into_owned()
        })
    };
    let out = reader(child.stdout.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    let err = reader(child.stderr.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    Running { description, child, start, out, err }
}

impl Running {
    /// The child's process id (`prlimit` execs the binary, so it is satrender's).
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Whether the child is still running.
    pub fn alive(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    /// Sends `signal` (a name `kill` understands: TERM, INT, KILL) to the child.
    pub fn signal(&self, signal: &str) {
        let status =
            Command::new("kill").arg(format!("-{signal}")).arg(self.pid().to_string()).status();
        assert!(matches!(status, Ok(s) if s.success()), "kill -{signal} {} failed", self.pid());
    }

    /// Waits for the child (killing it `timeout` from now) and collects what it did.
    pub fn finish(mut self, timeout: Duration) -> Outcome {
        let mut timed_out = false;
        let deadline = Instant::now() + timeout;
        let status: ExitStatus = loop {
            match self.child.try_wait() {
                Ok(Some(s)) => break s,
                Ok(None) if Instant::now() > deadline => {
                    timed_out = true;
                    let _ = self.child.kill();
                    match self.child.wait() {
                        Ok(s) => break s,
                        Err(e) => panic!("waiting for {}: {e}", self.description),
                    }
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(10)),
                Err(e) => panic!("waiting for {}: {e}", self.description),
            }
        };
        let elapsed = self.start.elapsed();
        use std::os::unix::process::ExitStatusExt;
        Outcome {
            command: self.description,
            code: status.code(),
            signal: status.signal(),
            timed_out,
            elapsed,
            stdout: self.out.join().unwrap_or_default(),
            stderr: self.err.join().unwrap_or_default(),
        }
    }
}

/// Runs `cmd` to completion or until `timeout`, capturing output.
pub fn run(cmd: Command, timeout: Duration) -> Outcome {
    spawn(cmd).finish(timeout)
}

/// `--backend NAME` when `SATRENDER_TEST_BACKEND` asks for one backend, else nothing
/// (the build's default).
pub fn forced_backend() -> Option<String> {
    std::env::var("SATRENDER_TEST_BACKEND").ok().filter(|b| !b.is_empty())
}

/// Runs `satrender args...` in `cwd` with the memory limit and `timeout`.
pub fn satrender_in(cwd: &Path, args: &[&str], timeout: Duration) -> Outcome {
    run(command(args, cwd), timeout)
}

/// Files left in `dir` (names only, sorted).
pub fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect(),
        Err(_) => Vec::new(),
    };
    names.sort();
    names
}
