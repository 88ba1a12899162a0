//! The test harness's sandbox: a private network namespace for every test process that
//! includes this module, and the Python environments the interoperability tests need, created
//! on first use.
//!
//! # Network
//! DDS discovers peers by multicast and unicast on every interface its library picks, and the
//! libraries' defaults differ (RustDDS, Fast DDS, Cyclone DDS). Rather than trust each of them
//! to stay on loopback, the test process leaves the machine's network before `main` runs: an
//! `.init_array` constructor calls `unshare(CLONE_NEWNET)` while the process is still
//! single-threaded, brings `lo` up with multicast and routes `224.0.0.0/4` through it. Every
//! thread the tests start and every process they spawn (the node, replay, Cyclone DDS and rclpy
//! peers) inherits that namespace, which has no interface but loopback, so no DDS packet can
//! reach the real network whatever any library's defaults are. Each test binary gets its own
//! namespace; each test still uses its own `ROS_DOMAIN_ID`.
//!
//! Where a namespace cannot be made (not root, or no user namespaces), the constructor says so
//! on the test output and the tests fall back to the loopback settings they pass anyway
//! (`ROS_LOCALHOST_ONLY=1`, `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`, a loopback-only
//! `CYCLONEDDS_URI`, RustDDS bound to 127.0.0.1).
//!
//! # Python environments
//! [`python_env`] (Cyclone DDS binding, MCAP readers, rosidl parser) and [`ros2_env`] (rclpy
//! on Fast DDS from PyPI wheels, with `msg/` built by colcon) are created under
//! `target/tmp/test-env/` by the repository's own scripts the first time a test asks, under an
//! exclusive file lock (several test binaries start at once), and reused afterwards. Each
//! directory is named by a hash of the files that define it, so a change to the pinned
//! requirements, the setup script or `msg/` builds a fresh one. Installers need the package
//! index, which the private namespace cannot reach: they run on a thread that has re-entered the
//! machine's namespace. A failed install fails the test with the installer's own output.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::fs::{self, File};
use std::io::Write;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicI32, AtomicU8, Ordering};
use std::sync::OnceLock;
use std::time::Instant;

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

// ---------------------------------------------------------------------------------------------
// Network namespace

/// Where this test process's DDS traffic can go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Confinement {
    /// In a private network namespace with only loopback: nothing can leave the process tree.
    PrivateNamespace,
    /// No namespace could be made; the tests' loopback settings are all that keep DDS local.
    LoopbackSettingsOnly,
}

const STATE_UNSET: u8 = 0;
const STATE_PRIVATE: u8 = 1;
const STATE_FALLBACK: u8 = 2;

/// What the constructor achieved.
static STATE: AtomicU8 = AtomicU8::new(STATE_UNSET);
/// A descriptor of the machine's own network namespace, kept open for the installers.
static HOST_NS_FD: AtomicI32 = AtomicI32::new(-1);

/// Runs before `main`, while the process has one thread (required for a process-wide
/// `unshare`: later threads would stay behind).
#[used]
#[link_section = ".init_array"]
static ENTER_PRIVATE_NETWORK: extern "C" fn() = enter_private_network;

extern "C" fn enter_private_network() {
    match unshare_network() {
        Ok(host_fd) => {
            HOST_NS_FD.store(host_fd, Ordering::SeqCst);
            STATE.store(STATE_PRIVATE, Ordering::SeqCst);
        }
        Err(reason) => {
            STATE.store(STATE_FALLBACK, Ordering::SeqCst);
            note(&format!(
                "sandbox: no private network namespace ({reason}); DDS is kept on loopback only \
                 by the tests' settings (ROS_LOCALHOST_ONLY=1, ROS_AUTOMATIC_DISCOVERY_RANGE=\
                 LOCALHOST, loopback CYCLONEDDS_URI). Run the tests as root for full confinement."
            ));
        }
    }
}

/// Writes one line straight to the process's stderr, past libtest's output capture, so the
/// note shows in `cargo test`'s output.
fn note(text: &str) {
    let line = format!("{text}\n");
    // SAFETY: writing a valid buffer to fd 2.
    unsafe {
        libc::write(2, line.as_ptr().cast(), line.len());
    }
}

fn errno_text(what: &str) -> String {
    format!("{what}: {}", std::io::Error::last_os_error())
}

/// Leaves the machine's network namespace for a new one with loopback up, multicast on and
/// `224.0.0.0/4` routed through `lo`. Returns a descriptor of the machine's namespace.
fn unshare_network() -> Result<i32, String> {
    // SAFETY: plain system calls on valid, NUL-terminated paths and owned descriptors.
    unsafe {
        let host = libc::open(
            c"/proc/self/ns/net".as_ptr(),
            libc::O_RDONLY | libc::O_CLOEXEC,
        );
        if host < 0 {
            return Err(errno_text("open /proc/self/ns/net"));
        }
        if libc::unshare(libc::CLONE_NEWNET) != 0 {
            let reason = errno_text("unshare(CLONE_NEWNET)");
            libc::close(host);
            return Err(reason);
        }
        if let Err(reason) = loopback_with_multicast() {
            // Half-made namespace: go back rather than run without loopback.
            libc::setns(host, libc::CLONE_NEWNET);
            libc::close(host);
            return Err(reason);
        }
        Ok(host)
    }
}

/// The kernel's `struct rtentry` (glibc does not export it to the `libc` crate).
#[repr(C)]
struct RtEntry {
    rt_pad1: libc::c_ulong,
    rt_dst: libc::sockaddr,
    rt_gateway: libc::sockaddr,
    rt_genmask: libc::sockaddr,
    rt_flags: libc::c_ushort,
    rt_pad2: libc::c_short,
    rt_pad3: libc::c_ulong,
    rt_tos: libc::c_uchar,
    rt_class: libc::c_uchar,
    rt_pad4: [libc::c_short; 3],
    rt_metric: libc::c_short,
    rt_dev: *mut libc::c_char,
    rt_mtu: libc::c_ulong,
    rt_window: libc::c_ulong,
    rt_irtt: libc::c_ushort,
}

fn ipv4_sockaddr(addr: [u8; 4]) -> libc::sockaddr {
    let sin = libc::sockaddr_in {
        sin_family: libc::AF_INET as libc::sa_family_t,
        sin_port: 0,
        sin_addr: libc::in_addr {
            s_addr: u32::from_ne_bytes(addr),
        },
        sin_zero: [0; 8],
    };
    // SAFETY: sockaddr_in and sockaddr have the same size on Linux.
    unsafe { std::mem::transmute::<libc::sockaddr_in, libc::sockaddr>(sin) }
}

/// `ip link set lo up multicast on; ip route add 224.0.0.0/4 dev lo`, without needing iproute2.
unsafe fn loopback_with_multicast() -> Result<(), String> {
    let fd = libc::socket(libc::AF_INET, libc::SOCK_DGRAM | libc::SOCK_CLOEXEC, 0);
    if fd < 0 {
        return Err(errno_text("socket"));
    }
    let socket = OwnedFd::from_raw_fd(fd);
    let mut ifr: libc::ifreq = std::mem::zeroed();
    for (i, b) in b"lo\0".iter().enumerate() {
        ifr.ifr_name[i] = *b as libc::c_char;
    }
    if libc::ioctl(socket.as_raw_fd(), libc::SIOCGIFFLAGS, &mut ifr) != 0 {
        return Err(errno_text("SIOCGIFFLAGS lo"));
    }
    ifr.ifr_ifru.ifru_flags |= (libc::IFF_UP | libc::IFF_MULTICAST) as libc::c_short;
    if libc::ioctl(socket.as_raw_fd(), libc::SIOCSIFFLAGS, &ifr) != 0 {
        return Err(errno_text("SIOCSIFFLAGS lo up multicast"));
    }
    let mut dev = *b"lo\0";
    let mut route: RtEntry = std::mem::zeroed();
    route.rt_dst = ipv4_sockaddr([224, 0, 0, 0]);
    route.rt_genmask = ipv4_sockaddr([240, 0, 0, 0]);
    route.rt_gateway = ipv4_sockaddr([0, 0, 0, 0]);
    route.rt_flags = libc::RTF_UP;
    route.rt_dev = dev.as_mut_ptr().cast();
    if libc::ioctl(socket.as_raw_fd(), libc::SIOCADDRT, &route) != 0 {
        return Err(errno_text("SIOCADDRT 224.0.0.0/4 dev lo"));
    }
    Ok(())
}

/// Where this process's DDS traffic can go. Call it first in every DDS test: it fails the test
/// if the sandbox's constructor did not run (the module was linked without its constructor).
pub fn confine() -> Confinement {
    match STATE.load(Ordering::SeqCst) {
        STATE_PRIVATE => Confinement::PrivateNamespace,
        STATE_FALLBACK => Confinement::LoopbackSettingsOnly,
        _ => panic!("sandbox: the network constructor did not run; DDS would not be confined"),
    }
}

/// The names of this process's network interfaces (`lo` alone inside the namespace), from
/// `/proc/net/dev` (which follows the reader's namespace, unlike `/sys/class/net`).
pub fn interfaces() -> Vec<String> {
    parse_interfaces(&fs::read_to_string("/proc/net/dev").unwrap_or_default())
}

/// The interface names in a `/proc/net/dev` listing.
pub fn parse_interfaces(dev: &str) -> Vec<String> {
    let mut names: Vec<String> = dev
        .lines()
        .skip(2)
        .filter_map(|l| l.split_once(':'))
        .map(|(name, _)| name.trim().to_string())
        .collect();
    names.sort();
    names
}

/// Runs `f` on a thread that has re-entered the machine's network namespace (for installers
/// that need the package index); on the current thread when there is no private namespace.
pub fn with_host_network<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    let host = HOST_NS_FD.load(Ordering::SeqCst);
    if host < 0 {
        return f();
    }
    std::thread::scope(|scope| {
        scope
            .spawn(|| {
                // SAFETY: a valid namespace descriptor kept open for the process's lifetime;
                // setns on this thread alone.
                let rc = unsafe { libc::setns(host, libc::CLONE_NEWNET) };
                assert_eq!(rc, 0, "{}", errno_text("setns to the host network"));
                f()
            })
            .join()
            .expect("installer thread")
    })
}

// ---------------------------------------------------------------------------------------------
// Python environments

/// FNV-1a, 64 bit: a content key that is the same on every machine and toolchain.
fn fnv1a(hash: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *hash ^= u64::from(*b);
        *hash = hash.wrapping_mul(0x100_0000_01b3);
    }
}

/// Every file below `path` (or `path` itself), relative names sorted.
fn files_below(path: &Path) -> Vec<PathBuf> {
    if path.is_file() {
        return vec![path.to_path_buf()];
    }
    let mut files = Vec::new();
    let mut stack = vec![path.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in fs::read_dir(&dir).unwrap_or_else(|e| panic!("read {}: {e}", dir.display())) {
            let entry = entry.expect("directory entry");
            let p = entry.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

/// A hash over the names and contents of `inputs` (repository-relative paths).
fn content_key(inputs: &[&str]) -> String {
    let root = repo();
    let mut hash = 0xcbf2_9ce4_8422_2325_u64;
    for input in inputs {
        for file in files_below(&root.join(input)) {
            let rel = file.strip_prefix(&root).unwrap_or(&file);
            fnv1a(&mut hash, rel.to_string_lossy().as_bytes());
            fnv1a(&mut hash, &[0]);
            let bytes = fs::read(&file).unwrap_or_else(|e| panic!("read {}: {e}", file.display()));
            fnv1a(&mut hash, &bytes);
            fnv1a(&mut hash, &[0]);
        }
    }
    format!("{hash:016x}")
}

/// An exclusive `flock` held until dropped.
struct FileLock(File);

impl FileLock {
    fn acquire(path: &Path) -> FileLock {
        let file = File::create(path).unwrap_or_else(|e| panic!("lock {}: {e}", path.display()));
        // SAFETY: flock on an open descriptor.
        let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX) };
        assert_eq!(rc, 0, "{}", errno_text("flock"));
        FileLock(file)
    }
}

/// The environments' parent directory.
fn env_root() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("test-env");
    fs::create_dir_all(&root).unwrap_or_else(|e| panic!("create {}: {e}", root.display()));
    root
}

/// Makes `name-<key>` by running `bash SCRIPT DIR` once, under a lock; returns the directory.
/// Older directories of the same name are removed once the new one is ready.
fn ensure(name: &str, script: &str, inputs: &[&str], what: &str) -> PathBuf {
    let key = content_key(inputs);
    let root = env_root();
    let dir = root.join(format!("{name}-{key}"));
    let ready = dir.join(".ready");
    if ready.exists() {
        return dir;
    }
    let _lock = FileLock::acquire(&root.join(format!("{name}.lock")));
    if ready.exists() {
        return dir; // another test binary made it while we waited
    }
    if dir.exists() {
        fs::remove_dir_all(&dir).unwrap_or_else(|e| panic!("remove {}: {e}", dir.display()));
    }
    fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("create {}: {e}", dir.display()));
    let log_path = dir.join("setup.log");
    note(&format!(
        "sandbox: creating {what} in {} (first use; log {})",
        dir.display(),
        log_path.display()
    ));
    let started = Instant::now();
    let status = with_host_network(|| {
        let log = File::create(&log_path).expect("setup log");
        Command::new("bash")
            .arg(repo().join(script))
            .arg(&dir)
            .current_dir(repo())
            .stdin(Stdio::null())
            .stdout(log.try_clone().expect("log"))
            .stderr(log)
            .status()
    });
    let log = fs::read_to_string(&log_path).unwrap_or_default();
    match status {
        Ok(s) if s.success() => {}
        Ok(s) => {
            let tail: Vec<&str> = log.lines().rev().take(80).collect();
            let tail: Vec<&str> = tail.into_iter().rev().collect();
            panic!(
                "creating {what} failed ({s}): `bash {script} {}`; last lines of {}:\n{}",
                dir.display(),
                log_path.display(),
                tail.join("\n")
            );
        }
        Err(e) => panic!("cannot run `bash {script}`: {e}"),
    }
    let mut marker = File::create(&ready).expect("ready marker");
    writeln!(marker, "{key}").expect("ready marker");
    note(&format!(
        "sandbox: {what} ready after {:.0} s",
        started.elapsed().as_secs_f64()
    ));
    remove_stale(&root, name, &dir);
    dir
}

/// Removes `name-*` directories other than `keep` (superseded by a change to their inputs).
fn remove_stale(root: &Path, name: &str, keep: &Path) {
    let prefix = format!("{name}-");
    if let Ok(entries) = fs::read_dir(root) {
        for entry in entries.flatten() {
            let path = entry.path();
            let file_name = entry.file_name().to_string_lossy().into_owned();
            if path != keep && path.is_dir() && file_name.starts_with(&prefix) {
                let _ = fs::remove_dir_all(&path);
            }
        }
    }
}

/// The venv with Cyclone DDS's Python binding, the MCAP readers (`mcap`, `mcap-ros2-support`,
/// `rosbags`), ROS 2's `.msg` parser and PyYAML (`tests/requirements.txt`).
pub struct PythonEnv {
    /// The venv's interpreter.
    pub python: PathBuf,
}

/// The Cyclone DDS / MCAP venv, created on first use.
pub fn python_env() -> &'static PythonEnv {
    static ENV: OnceLock<PythonEnv> = OnceLock::new();
    ENV.get_or_init(|| {
        let dir = ensure(
            "py",
            "scripts/setup-venv.sh",
            &[
                "tests/requirements.txt",
                "tests/requirements-nodeps.txt",
                "scripts/setup-venv.sh",
            ],
            "the Python venv (Cyclone DDS, MCAP readers, NeuroKit2, pyHRV)",
        );
        PythonEnv {
            python: dir.join("bin/python"),
        }
    })
}

impl PythonEnv {
    /// A command running the venv's interpreter.
    pub fn command(&self) -> Command {
        Command::new(&self.python)
    }
}

/// rclpy on Fast DDS (ROS 2 Kilted from PyPI) and the colcon-built `sh_cardio_msgs`.
pub struct Ros2Env {
    /// The environment root (`venv/`, `ws/`).
    pub dir: PathBuf,
    /// The variables `source ws/install/setup.bash` sets or changes.
    pub vars: BTreeMap<OsString, OsString>,
}

/// The ROS 2 environment, created on first use (venv and `colcon build` of `msg/`).
pub fn ros2_env() -> &'static Ros2Env {
    static ENV: OnceLock<Ros2Env> = OnceLock::new();
    ENV.get_or_init(|| {
        let dir = ensure(
            "ros2",
            "scripts/setup-ros2-env.sh",
            &[
                "tests/requirements-ros2.txt",
                "scripts/setup-ros2-env.sh",
                "msg",
            ],
            "the ROS 2 environment (rclpy on Fast DDS, colcon-built sh_cardio_msgs)",
        );
        let vars = sourced_vars(&dir.join("ws/install/setup.bash"));
        Ros2Env { dir, vars }
    })
}

/// The variables that sourcing `setup` adds or changes, against a plain `bash`.
fn sourced_vars(setup: &Path) -> BTreeMap<OsString, OsString> {
    let dump = |source: bool| -> BTreeMap<OsString, OsString> {
        let script = if source {
            format!("source '{}' >/dev/null && env -0", setup.display())
        } else {
            "env -0".to_string()
        };
        let out = Command::new("bash")
            .args(["-c", &script])
            .output()
            .expect("run bash");
        assert!(
            out.status.success(),
            "sourcing {} failed: {}",
            setup.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        out.stdout
            .split(|b| *b == 0)
            .filter_map(|entry| {
                let text = String::from_utf8_lossy(entry);
                let (k, v) = text.split_once('=')?;
                Some((OsString::from(k), OsString::from(v)))
            })
            .collect()
    };
    let before = dump(false);
    dump(true)
        .into_iter()
        .filter(|(k, v)| before.get(k) != Some(v) && k != "_" && k != "SHLVL")
        .collect()
}

impl Ros2Env {
    /// The venv's interpreter.
    pub fn python_path(&self) -> PathBuf {
        self.dir.join("venv/bin/python")
    }

    /// The venv's interpreter with the workspace sourced, on Fast DDS, discovery on localhost.
    pub fn python(&self) -> Command {
        let mut command = Command::new(self.python_path());
        command
            .envs(&self.vars)
            .env("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env_remove("ROS_LOCALHOST_ONLY")
            .env("PYTHONUNBUFFERED", "1");
        command
    }
}
