//! The client's unit tests on private state: how tags wrap.

use std::net::TcpStream;
use std::sync::atomic::Ordering;
use std::time::Duration;

use super::super::protocol::Tag;
use super::Client;

fn pair() -> Client {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let stream = TcpStream::connect(listener.local_addr().unwrap()).unwrap();
    Client::from_stream(stream, Duration::from_secs(1)).unwrap()
}

#[test]
fn command_tags_wrap_from_99999_to_00001_and_event_tags_from_e9999_to_e0001() {
    let mut c = pair();
    assert_eq!(c.command_tag(), Tag::Command(1));
    c.next_tag = 99_998;
    assert_eq!(c.command_tag(), Tag::Command(99_999));
    assert_eq!(c.command_tag(), Tag::Command(1));
    assert_eq!(c.shared.event_tag(), Tag::Event(1));
    c.shared.next_event.store(9_998, Ordering::SeqCst);
    assert_eq!(c.shared.event_tag(), Tag::Event(9_999));
    assert_eq!(c.shared.event_tag(), Tag::Event(1));
}
