//! The panels: each a small view over the part of the state it shows, asking the app for
//! anything that opens a dialog or takes long through `request::Request`s. The side
//! panel's tabs are drawn from the one table in [`tabs`].

pub mod analysis;
pub mod busy;
pub mod charts;
pub mod data;
pub mod identify;
pub mod import;
pub mod jog;
pub mod measure;
pub mod tabs;

/// Which tab the side panel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Tab {
    #[default]
    Jog,
    Data,
    Identify,
    Analysis,
    Measure,
}
