//! The I++ DME error numbers (spec 8.2), in one place for the client, the server and the
//! live measurement: the ones hexcal sends or reacts to, and the spec's table of every
//! predefined error with its default severity and text ([`spec_error`]).

pub const BUFFER_FULL: u16 = 0;
pub const ILLEGAL_TAG: u16 = 1;
pub const NO_SPACE_AT_POS_6: u16 = 2;
pub const ILLEGAL_CHARACTER: u16 = 7;
pub const PROTOCOL_ERROR: u16 = 8;
/// A stop whatever severity the server gives it: the client fails the command at once.
pub const EMERGENCY_STOP: u16 = 500;
pub const UNSUPPORTED_COMMAND: u16 = 501;
pub const INCORRECT_ARGUMENTS: u16 = 502;
pub const ARGUMENT_OUT_OF_RANGE: u16 = 504;
pub const ARGUMENT_NOT_RECOGNIZED: u16 = 505;
pub const ARGUMENT_NOT_SUPPORTED: u16 = 506;
pub const ILLEGAL_COMMAND: u16 = 507;
pub const BAD_ARGUMENT: u16 = 509;
pub const BAD_PROPERTY: u16 = 510;
pub const ERROR_PROCESSING_METHOD: u16 = 511;
pub const NO_DAEMONS_ARE_ACTIVE: u16 = 512;
pub const DAEMON_DOES_NOT_EXIST: u16 = 513;
pub const USE_CLEAR_ALL_ERRORS: u16 = 514;
pub const ILLEGAL_TOUCH: u16 = 1001;
pub const ERROR_DURING_HOME: u16 = 1005;
/// The plate is not where the model puts it: the live measurement probes the pose again
/// rather than stop.
pub const SURFACE_NOT_FOUND: u16 = 1006;
pub const OUT_OF_MACHINE_VOLUME: u16 = 1008;
pub const VECTOR_HAS_NO_NORM: u16 = 1010;
pub const TOOL_NOT_FOUND: u16 = 1502;
pub const TOOL_NOT_DEFINED: u16 = 1503;

/// The spec's predefined errors (section 8.2): number, default severity, text.
const SPEC_ERRORS: &[(u16, u8, &str)] = &[
    (0, 0, "Buffer full"),
    (1, 2, "Illegal tag"),
    (2, 2, "No space at pos. 6"),
    (3, 2, "Reserved"),
    (4, 2, "Reserved"),
    (5, 2, "Reserved"),
    (6, 2, "Transaction aborted (Use ClearAllErrors To Continue)"),
    (7, 3, "Illegal character"),
    (8, 3, "Protocol error"),
    (500, 3, "Emergency stop"),
    (501, 3, "Unsupported command"),
    (502, 3, "Incorrect arguments"),
    (503, 9, "Controller communications failure"),
    (504, 1, "Argument out of range"),
    (505, 3, "Argument not recognized"),
    (506, 3, "Argument not supported"),
    (507, 3, "Illegal command"),
    (508, 3, "Bad context"),
    (509, 3, "Bad argument"),
    (510, 3, "Bad property"),
    (511, 3, "Error processing method"),
    (512, 1, "No daemons are active"),
    (513, 2, "Daemon does not exist"),
    (514, 2, "Use ClearAllErrors to continue"),
    (515, 2, "Daemon already exists"),
    (1000, 3, "Machine in error state"),
    (1001, 2, "Illegal touch"),
    (1002, 9, "Axis does not exist"),
    (1003, 2, "No touch"),
    (1004, 9, "Number of angles not supported on current device"),
    (1005, 3, "Error during home"),
    (1006, 2, "Surface not found"),
    (1007, 3, "Theta out of range"),
    (1008, 3, "Target position out of machine volume"),
    (1009, 3, "Air pressure out of range"),
    (1010, 2, "Vector has no norm"),
    (1011, 2, "Unable to move"),
    (1012, 2, "Bad lock combinations"),
    (1500, 3, "Failed to re-seat head"),
    (1501, 3, "Probe not armed"),
    (1502, 3, "Tool not found"),
    (1503, 3, "Tool not defined"),
    (2000, 3, "Tool not calibrated"),
    (2001, 2, "Head error excessive force"),
    (2002, 3, "Type of probe does not allow this operation"),
    (2500, 3, "Machine limit encountered [Move Out Of Limits]"),
    (2501, 3, "Axis not active"),
    (2502, 3, "Axis position error"),
    (2503, 9, "Scale read head failure"),
    (2504, 3, "Collision"),
    (2505, 2, "Specified angle out of range"),
    (2506, 2, "Part not aligned"),
];

/// The default severity and the text of a predefined error (spec 8.2).
pub fn spec_error(code: u16) -> Option<(u8, &'static str)> {
    SPEC_ERRORS
        .iter()
        .find(|(c, _, _)| *c == code)
        .map(|(_, s, t)| (*s, *t))
}
