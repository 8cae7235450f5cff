//! Faulhaber MCBL/MCDC motion controllers over their ASCII protocol.
//!
//! Protocol (see `docs/PROTOCOLS.md`): a command is `[node]COMMAND[argument]\r`, replies end
//! `\r\n`. The driver always sends a node prefix (an unprefixed command is a broadcast that
//! no drive answers) and sets answer mode `ANSW2` first, so every command is answered by
//! `OK`, a value, or an error line (`Unknown command`, `Invalid parameter`, `Overflow`,
//! `Limit`, `Disabled`), which becomes [`Error::Protocol`](crate::Error::Protocol).
//!
//! Design:
//! - [`FaulhaberLine`] owns the transport of one serial line, on which several drives
//!   (nodes) may sit (thesis: node 1 = Y, node 2 = X). It has the one reader of that line:
//!   every received line is either the answer to the pending command or an asynchronous
//!   notification (`p` = position reached after `NP`, `v` = velocity reached after `NV`),
//!   which is recorded and never mistaken for an answer.
//! - A notification carries no node number. With one armed notification on the line the
//!   `p` is trusted; with several, the line resolves which drive arrived by querying `POS`
//!   of each armed node (and `GST` bit 2 as a fallback).
//! - Waiting for arrival: `p` first; if it does not come in time, the line falls back to
//!   polling `POS`/`GST` for a grace period, so a lost notification does not abort a run,
//!   while a stalled or limited drive is reported with its status.
//! - Every request has a timeout and bounded retries. Only requests that are safe to repeat
//!   are retried (queries and settings; never `LR`, whose effect accumulates — the driver
//!   makes relative moves with `LA` to an absolute target it computed and checked).
//! - [`Axis`] wraps one node with the rig configuration: degrees at the API, counts on the
//!   wire, software limits checked before anything is sent ([`Error::Limit`](crate::Error::Limit)).

mod axis;
mod line;
mod notify;
mod reply;

pub use axis::{Axis, AxisParams};
pub use line::{DriveSetup, FaulhaberLine, LineOptions, SharedLine, shared};
pub use reply::{DriveStatus, Reply};
