//! The twin's script port: it takes a program text and runs it when it is this project's
//! control program (by its register protocol); anything else is logged and ignored.

use std::io::Read;
use std::net::TcpStream;
use std::sync::Arc;
use std::time::Duration;

use super::Shared;
use crate::ur::program::parse_script;

/// Longest program text taken, bytes.
const MAX_SCRIPT_BYTES: u64 = 1 << 20;

pub(crate) fn serve(shared: &Arc<Shared>, stream: TcpStream) {
    let _ = stream.set_read_timeout(Some(Duration::from_secs(2)));
    let mut text = String::new();
    if let Err(e) = stream.take(MAX_SCRIPT_BYTES).read_to_string(&mut text) {
        log::warn!("UR twin: reading a script: {e}");
        return;
    }
    let mut s = shared.lock();
    match parse_script(&text) {
        Some(params) => {
            if let Err(e) = s.start_program(params) {
                s.events.push(format!("program refused: {e}"));
                log::warn!("UR twin: {e}");
            }
        }
        None => {
            let what = format!(
                "ignored a {}-byte script: the twin runs only the FABCO control program",
                text.len()
            );
            log::warn!("UR twin: {what}");
            s.events.push(what);
        }
    }
}
