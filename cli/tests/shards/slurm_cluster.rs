//! A one-node Slurm cluster on localhost, started from a private folder for one test: its own
//! munge key and socket, a generated slurm.conf (2 CPUs, RealMemory, free ports,
//! proctrack/linuxproc, task/none, no accounting), munged, slurmctld and slurmd in the
//! foreground as children of the test with their stdio detached and every inherited descriptor
//! closed. Dropping it cancels its jobs and stops the daemons, also when the test fails.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The Debian packages the cluster needs.
const PACKAGES: [&str; 4] = ["slurmctld", "slurmd", "slurm-client", "munge"];

pub struct Cluster {
    pub dir: tempfile::TempDir,
    pub conf: PathBuf,
    daemons: Vec<(&'static str, Child)>,
}

fn have(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool} >/dev/null")])
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

fn run(cmd: &mut Command) -> Result<String, String> {
    let o = cmd.output().map_err(|e| format!("{cmd:?}: {e}"))?;
    if o.status.success() {
        Ok(String::from_utf8_lossy(&o.stdout).into_owned())
    } else {
        Err(format!(
            "{cmd:?}: {}\n{}{}",
            o.status,
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ))
    }
}

/// Installs the packages with apt (as root) unless the daemons are already there.
fn install() -> Result<(), String> {
    if ["slurmctld", "slurmd", "sbatch", "munged"]
        .iter()
        .all(|t| have(t))
    {
        return Ok(());
    }
    if !have("apt-get") {
        return Err("slurm is not installed and there is no apt-get".into());
    }
    let apt = |args: &[&str]| {
        run(Command::new("apt-get")
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .stdin(Stdio::null()))
    };
    let mut install = vec!["install", "-y", "-q", "--no-install-recommends"];
    install.extend(PACKAGES);
    if apt(&install).is_err() {
        apt(&["update", "-q"])?;
        apt(&install)?;
    }
    Ok(())
}

fn free_port() -> Result<u16, String> {
    let l = std::net::TcpListener::bind("127.0.0.1:0").map_err(|e| format!("a free port: {e}"))?;
    l.local_addr()
        .map(|a| a.port())
        .map_err(|e| format!("a free port: {e}"))
}

/// Starts `program args` through bash, which closes every descriptor above 2 it inherited, in
/// the cluster folder, with stdio on /dev/null.
fn daemon(dir: &Path, program: &str, args: &[String]) -> Result<Child, String> {
    let script = r#"for fd in /proc/$$/fd/*; do fd=${fd##*/}; if [ "$fd" -gt 2 ]; then eval "exec $fd>&-"; fi; done 2>/dev/null; exec "$@""#;
    Command::new("bash")
        .arg("-c")
        .arg(script)
        .arg("daemon")
        .arg(program)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| format!("{program}: {e}"))
}

fn tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(15)..].join("\n")
}

impl Cluster {
    /// Installs Slurm and munge if needed and starts the cluster; why not, if it cannot.
    pub fn start() -> Result<Cluster, String> {
        if run(Command::new("id").arg("-u"))?.trim() != "0" {
            return Err("the test cluster runs its daemons as root".into());
        }
        install()?;
        let dir = tempfile::Builder::new()
            .prefix("irispath-slurm-")
            .tempdir()
            .map_err(|e| e.to_string())?;
        let d = dir.path().to_path_buf();
        let d = d.as_path();
        let mode = |p: &Path, m: u32| {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(p, std::fs::Permissions::from_mode(m))
                .map_err(|e| format!("{}: {e}", p.display()))
        };
        // munged checks that every folder above its socket is searchable by all.
        mode(d, 0o755)?;
        for sub in ["munge", "munge/run", "state", "spool", "log"] {
            std::fs::create_dir_all(d.join(sub)).map_err(|e| e.to_string())?;
            mode(&d.join(sub), 0o755)?;
        }
        let key = d.join("munge/munge.key");
        let mut bytes = vec![0u8; 1024];
        std::fs::File::open("/dev/urandom")
            .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut bytes))
            .map_err(|e| format!("a munge key: {e}"))?;
        std::fs::write(&key, &bytes).map_err(|e| e.to_string())?;
        mode(&key, 0o400)?;
        let socket = d.join("munge/run/munge.socket.2");
        let host = run(Command::new("hostname").arg("-s"))?.trim().to_string();
        let mem_mb = std::fs::read_to_string("/proc/meminfo")
            .ok()
            .and_then(|m| {
                m.lines()
                    .find(|l| l.starts_with("MemTotal:"))
                    .and_then(|l| l.split_whitespace().nth(1))
                    .and_then(|kb| kb.parse::<u64>().ok())
            })
            .map(|kb| kb / 1024 / 2)
            .unwrap_or(1024);
        let (ctld_port, d_port) = (free_port()?, free_port()?);
        let p = |s: &str| d.join(s).display().to_string();
        let conf_text = format!(
            "ClusterName=irispath-test\n\
             SlurmctldHost={host}(127.0.0.1)\n\
             SlurmctldPort={ctld_port}\n\
             SlurmdPort={d_port}\n\
             SlurmUser=root\n\
             SlurmdUser=root\n\
             AuthType=auth/munge\n\
             AuthInfo=socket={socket}\n\
             CredType=cred/munge\n\
             StateSaveLocation={state}\n\
             SlurmdSpoolDir={spool}\n\
             SlurmctldPidFile={ctld_pid}\n\
             SlurmdPidFile={d_pid}\n\
             SlurmctldLogFile={ctld_log}\n\
             SlurmdLogFile={d_log}\n\
             ProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\n\
             AccountingStorageType=accounting_storage/none\n\
             SelectType=select/cons_tres\n\
             SelectTypeParameters=CR_CPU\n\
             SchedulerType=sched/backfill\n\
             MpiDefault=none\n\
             ReturnToService=2\n\
             InactiveLimit=0\n\
             MinJobAge=600\n\
             KillWait=5\n\
             Waittime=0\n\
             NodeName={host} NodeAddr=127.0.0.1 CPUs=2 RealMemory={mem_mb} State=UNKNOWN\n\
             PartitionName=test Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
            socket = socket.display(),
            state = p("state"),
            spool = p("spool"),
            ctld_pid = p("slurmctld.pid"),
            d_pid = p("slurmd.pid"),
            ctld_log = p("log/slurmctld.log"),
            d_log = p("log/slurmd.log"),
        );
        let conf = d.join("slurm.conf");
        std::fs::write(&conf, conf_text).map_err(|e| e.to_string())?;
        let mut cluster = Cluster {
            conf: conf.clone(),
            daemons: Vec::new(),
            dir,
        };
        let d = cluster.dir.path().to_path_buf();
        let s = |p: &Path| p.display().to_string();
        let munged = daemon(
            &d,
            "munged",
            &[
                "-F".into(),
                format!("--key-file={}", s(&key)),
                format!("--socket={}", s(&socket)),
                format!("--pid-file={}", p("munge/run/munged.pid")),
                format!("--seed-file={}", p("munge/seed")),
                format!("--log-file={}", p("log/munged.log")),
            ],
        )?;
        cluster.daemons.push(("munged", munged));
        cluster.wait("munged's socket", Duration::from_secs(20), |_| {
            socket.exists()
        })?;
        let ctld = daemon(
            &d,
            "slurmctld",
            &["-D".into(), "-i".into(), "-f".into(), s(&conf)],
        )?;
        cluster.daemons.push(("slurmctld", ctld));
        let slurmd = daemon(
            &d,
            "slurmd",
            &["-D".into(), "-N".into(), host, "-f".into(), s(&conf)],
        )?;
        cluster.daemons.push(("slurmd", slurmd));
        cluster.wait("an idle node", Duration::from_secs(60), |c| {
            c.command("sinfo")
                .args(["-h", "-o", "%T"])
                .output()
                .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
                .unwrap_or(false)
        })?;
        Ok(cluster)
    }

    /// Polls `ready` every 200 ms; on timeout, the daemons' logs in the error.
    pub fn wait(
        &mut self,
        what: &str,
        timeout: Duration,
        mut ready: impl FnMut(&Cluster) -> bool,
    ) -> Result<(), String> {
        let start = Instant::now();
        while start.elapsed() < timeout {
            if ready(self) {
                return Ok(());
            }
            let exited = self
                .daemons
                .iter_mut()
                .find_map(|(name, child)| match child.try_wait() {
                    Ok(Some(status)) => Some(format!("{name} exited ({status})")),
                    _ => None,
                });
            if let Some(why) = exited {
                return Err(format!("{why}\n{}", self.logs()));
            }
            std::thread::sleep(Duration::from_millis(200));
        }
        Err(format!(
            "{what} within {} s\n{}",
            timeout.as_secs(),
            self.logs()
        ))
    }

    /// The last lines of every daemon log.
    pub fn logs(&self) -> String {
        ["munged.log", "slurmctld.log", "slurmd.log"]
            .iter()
            .map(|l| format!("--- {l}\n{}", tail(&self.dir.path().join("log").join(l))))
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// A Slurm client command talking to this cluster.
    pub fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// `squeue` lines `id state reason` of every job still queued or running.
    pub fn queue(&self) -> Vec<String> {
        self.command("squeue")
            .args(["-h", "-o", "%i %T %r"])
            .output()
            .map(|o| {
                String::from_utf8_lossy(&o.stdout)
                    .lines()
                    .map(str::to_string)
                    .collect()
            })
            .unwrap_or_default()
    }

    /// `JobState` of a job from `scontrol show job` (kept for MinJobAge after it ends).
    pub fn job_state(&self, id: &str) -> String {
        let out = self
            .command("scontrol")
            .args(["show", "job", id])
            .output()
            .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
            .unwrap_or_default();
        out.split_whitespace()
            .find_map(|w| w.strip_prefix("JobState="))
            .unwrap_or("?")
            .to_string()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = self
            .command("scancel")
            .args(["--user", "root", "--full"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
        // slurmd, slurmctld, then munged: SIGTERM, then SIGKILL after 5 s.
        for (_, child) in self.daemons.iter_mut().rev() {
            let _ = Command::new("kill")
                .args(["-TERM", &child.id().to_string()])
                .stderr(Stdio::null())
                .status();
            let start = Instant::now();
            loop {
                match child.try_wait() {
                    Ok(Some(_)) => break,
                    _ if start.elapsed() > Duration::from_secs(5) => {
                        let _ = child.kill();
                        let _ = child.wait();
                        break;
                    }
                    _ => std::thread::sleep(Duration::from_millis(100)),
                }
            }
        }
    }
}
