//! A TCP link on loopback that can be cut: [`Relay`] listens on a loopback port and relays
//! each connection to a target address, until it is cut ([`Relay::set_down`]). Cut, it
//! behaves as a link whose cable is pulled: it stops carrying bytes either way and takes no
//! new connection, but closes nothing; what the ends write waits in their sockets' buffers
//! (and, once those are full, blocks the writers), and flows again when the link is back,
//! unless an end gave the connection up meanwhile (Zenoh's lease, 10 s by default). This is
//! what `ip link set … down` does to a TCP connection between network namespaces, where no
//! namespaces can be made.
//!
//! ```
//! use std::io::{Read as _, Write as _};
//! use imss_net::relay::Relay;
//! let target = std::net::TcpListener::bind("127.0.0.1:0")?;
//! let relay = Relay::open(target.local_addr()?)?;
//! let mut a = std::net::TcpStream::connect(("127.0.0.1", relay.port()))?;
//! let (mut b, _) = target.accept()?;
//! a.write_all(b"floor 1")?;
//! let mut got = [0u8; 7];
//! b.read_exact(&mut got)?;
//! assert_eq!(&got, b"floor 1");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::io::{ErrorKind, Read as _, Write as _};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crate::error::Result;

/// How often a relay's threads look at the link's state.
const TICK: Duration = Duration::from_millis(5);

/// The link's switches, shared by its threads.
#[derive(Default)]
struct State {
    down: AtomicBool,
    closed: AtomicBool,
}

/// A TCP relay on a loopback port that can be cut and restored; its threads end when it is
/// dropped.
pub struct Relay {
    port: u16,
    state: Arc<State>,
}

impl Relay {
    /// Listens on a free loopback port and relays every connection to `to`.
    ///
    /// # Errors
    /// No loopback port can be bound.
    pub fn open(to: SocketAddr) -> Result<Self> {
        let listener = TcpListener::bind("127.0.0.1:0")?;
        listener.set_nonblocking(true)?;
        let port = listener.local_addr()?.port();
        let state = Arc::new(State::default());
        let s = state.clone();
        std::thread::spawn(move || accept(&listener, to, &s));
        Ok(Self { port, state })
    }

    /// The loopback port it listens on.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// Cuts the link (`true`) or restores it (`false`).
    pub fn set_down(&self, down: bool) {
        self.state.down.store(down, Ordering::SeqCst);
    }
}

impl Drop for Relay {
    fn drop(&mut self) {
        self.state.closed.store(true, Ordering::SeqCst);
    }
}

/// Accepts while the link is up and relays each connection to `to`.
fn accept(listener: &TcpListener, to: SocketAddr, state: &Arc<State>) {
    while !state.closed.load(Ordering::SeqCst) {
        if state.down.load(Ordering::SeqCst) {
            std::thread::sleep(TICK);
            continue;
        }
        let Ok((a, _)) = listener.accept() else {
            std::thread::sleep(TICK);
            continue;
        };
        let Ok(b) = TcpStream::connect(to) else { continue };
        let halves = (a.try_clone(), b.try_clone());
        let (Ok(a2), Ok(b2)) = halves else { continue };
        for (from, into) in [(a, b2), (b, a2)] {
            let s = state.clone();
            std::thread::spawn(move || pipe(from, into, &s));
        }
    }
}

/// Copies `from` to `into` while the link is up, until either end closes or the relay is
/// dropped; while it is down, reads nothing (the writer's buffers fill, as on a cut cable).
fn pipe(mut from: TcpStream, mut into: TcpStream, state: &State) {
    let _ = (from.set_nonblocking(false), from.set_read_timeout(Some(TICK)), into.set_nodelay(true));
    let mut buf = [0u8; 16 * 1024];
    while !state.closed.load(Ordering::SeqCst) {
        if state.down.load(Ordering::SeqCst) {
            std::thread::sleep(TICK);
            continue;
        }
        match from.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => {
                if into.write_all(&buf[..n]).is_err() {
                    break;
                }
            }
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted) => {}
            Err(_) => break,
        }
    }
    let _ = (from.shutdown(Shutdown::Both), into.shutdown(Shutdown::Both));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cut_link_holds_what_is_sent_and_delivers_it_when_restored() {
        let target = TcpListener::bind("127.0.0.1:0").expect("binds");
        let relay = Relay::open(target.local_addr().expect("address")).expect("opens");
        let mut a = TcpStream::connect(("127.0.0.1", relay.port())).expect("connects");
        let (mut b, _) = target.accept().expect("relayed");
        b.set_read_timeout(Some(Duration::from_millis(200))).expect("timeout");
        relay.set_down(true);
        std::thread::sleep(Duration::from_millis(20));
        a.write_all(b"held").expect("writes");
        let mut got = [0u8; 4];
        assert!(b.read_exact(&mut got).is_err(), "nothing crosses a cut link");
        relay.set_down(false);
        b.set_read_timeout(Some(Duration::from_secs(2))).expect("timeout");
        b.read_exact(&mut got).expect("delivered once restored");
        assert_eq!(&got, b"held");
    }
}
