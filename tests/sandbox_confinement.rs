//! The test sandbox itself: a test process that includes `tests/sandbox` lives in a private
//! network namespace with loopback alone, the processes it starts inherit it, and the installers'
//! thread reaches the machine's own namespace.

#[path = "sandbox/mod.rs"]
mod sandbox;

use std::net::{Ipv4Addr, UdpSocket};
use std::process::Command;
use std::time::Duration;

use sandbox::Confinement;

fn running_as_root() -> bool {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

fn namespace_of_this_thread() -> String {
    std::fs::read_link("/proc/thread-self/ns/net")
        .expect("read /proc/thread-self/ns/net")
        .to_string_lossy()
        .into_owned()
}

#[test]
fn as_root_the_test_process_has_loopback_alone() {
    let confinement = sandbox::confine();
    if !running_as_root() {
        assert_eq!(confinement, Confinement::LoopbackSettingsOnly);
        return;
    }
    assert_eq!(confinement, Confinement::PrivateNamespace);
    assert_eq!(sandbox::interfaces(), vec!["lo".to_string()]);
}

#[test]
fn multicast_sent_in_the_namespace_comes_back_over_loopback() {
    sandbox::confine();
    // What DDS discovery needs: a datagram to a multicast group (RustDDS's and Fast DDS's
    // default 239.255.0.1) is delivered to a member on loopback.
    let group = Ipv4Addr::new(239, 255, 0, 1);
    let receiver = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0)).expect("bind");
    receiver
        .join_multicast_v4(&group, &Ipv4Addr::LOCALHOST)
        .expect("join 239.255.0.1 on lo");
    receiver
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let port = receiver.local_addr().unwrap().port();
    let sender = UdpSocket::bind((Ipv4Addr::LOCALHOST, 0)).expect("bind sender");
    sender.set_multicast_loop_v4(true).unwrap();
    sender
        .send_to(b"spdp?", (group, port))
        .expect("send to the multicast group");
    let mut buf = [0u8; 16];
    let (n, _) = receiver
        .recv_from(&mut buf)
        .expect("the datagram comes back");
    assert_eq!(&buf[..n], b"spdp?");
}

#[test]
fn a_spawned_process_inherits_the_private_namespace() {
    sandbox::confine();
    let out = Command::new("cat")
        .arg("/proc/net/dev")
        .output()
        .expect("run cat");
    let names = sandbox::parse_interfaces(&String::from_utf8_lossy(&out.stdout));
    if running_as_root() {
        assert_eq!(names, vec!["lo".to_string()], "a child sees {names:?}");
    }
    let child_ns = Command::new("readlink")
        .arg("/proc/self/ns/net")
        .output()
        .expect("run readlink");
    assert_eq!(
        String::from_utf8_lossy(&child_ns.stdout).trim(),
        namespace_of_this_thread(),
        "the child is in the test's namespace"
    );
}

#[test]
fn the_multicast_route_goes_through_loopback() {
    if sandbox::confine() != Confinement::PrivateNamespace {
        return;
    }
    let routes = std::fs::read_to_string("/proc/net/route").expect("/proc/net/route");
    // 224.0.0.0/4 in the kernel's little-endian hex: destination 000000E0, mask 000000F0.
    assert!(
        routes
            .lines()
            .any(|l| l.starts_with("lo\t000000E0") && l.contains("000000F0")),
        "no 224.0.0.0/4 route on lo:\n{routes}"
    );
}

#[test]
fn installers_run_in_the_machines_own_namespace() {
    if sandbox::confine() != Confinement::PrivateNamespace {
        return;
    }
    let ours = namespace_of_this_thread();
    let theirs = sandbox::with_host_network(namespace_of_this_thread);
    assert_ne!(
        ours, theirs,
        "the installer thread left the private namespace"
    );
    assert_eq!(
        namespace_of_this_thread(),
        ours,
        "the test thread stays in the private namespace"
    );
}
