//! Where an I++ DME server listens: the spec's port, and the address on this machine that
//! `hexcal simulate --serve-ippdme 1294` serves, the window's default and the example every
//! message about an address gives.

/// The port the spec gives I++ DME servers.
pub const PORT: u16 = 1294;

/// A server on this machine at [`PORT`].
pub const DEFAULT_ADDRESS: &str = "127.0.0.1:1294";

#[cfg(test)]
mod tests {
    #[test]
    fn the_default_address_is_on_the_port() {
        assert_eq!(super::DEFAULT_ADDRESS, format!("127.0.0.1:{}", super::PORT));
    }
}
