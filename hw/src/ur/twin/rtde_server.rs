//! The twin's RTDE server: one thread per connection reads packets, another answers them and
//! sends data packages.

use std::io::Write;
use std::net::TcpStream;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use super::{Shared, TwinClock, TwinState};
use crate::ur::rtde::codec::recipe_from_reply;
use crate::ur::rtde::{
    ClientPacket, MessageLevel, PROTOCOL_VERSION, Recipe, RtdeResult, ServerPacket, TextMessage, read_frame,
};

/// The recipe the twin grants: every variable known and free (the client's own check of a
/// reply, from the same codec).
fn accepted_recipe(id: u8, variables: &[String], types: &[String]) -> Option<Recipe> {
    if variables.is_empty() {
        return None;
    }
    recipe_from_reply(id, variables, types).ok()
}

struct Connection {
    id: u64,
    shared: Arc<Shared>,
    writer: TcpStream,
    protocol_ok: bool,
    /// The output recipe being sent (a newer setup replaces it), and every how many servo ticks.
    outputs: Option<Recipe>,
    output_every_ticks: u64,
    /// Every input recipe set up on this connection, by id (a client may use several, as
    /// ur_rtde's IO interface does: one per kind of command).
    inputs: Vec<Recipe>,
    /// The id the next accepted recipe gets: as a controller does, each accepted setup gets a
    /// new one, counting from 1 on the connection.
    next_recipe_id: u8,
    started: bool,
    last_sent_tick: u64,
}

pub(crate) fn serve(shared: &Arc<Shared>, stream: TcpStream) {
    let Ok(reader_stream) = stream.try_clone() else {
        return;
    };
    let (tx, rx) = mpsc::sync_channel::<RtdeResult<ClientPacket>>(256);
    let reader = std::thread::Builder::new()
        .name("ur-twin-rtde-read".into())
        .spawn(move || {
            let mut r = std::io::BufReader::new(reader_stream);
            loop {
                let p = read_frame(&mut r).and_then(|f| ClientPacket::decode(&f));
                let failed = p.is_err();
                if tx.send(p).is_err() || failed {
                    return;
                }
            }
        });
    if reader.is_err() {
        return;
    }
    let generation = shared.drop_generation.load(Ordering::SeqCst);
    let mut c = Connection {
        id: shared.next_connection.fetch_add(1, Ordering::SeqCst),
        shared: Arc::clone(shared),
        writer: stream,
        protocol_ok: false,
        outputs: None,
        output_every_ticks: 1,
        inputs: Vec::new(),
        next_recipe_id: 1,
        started: false,
        last_sent_tick: 0,
    };
    loop {
        if c.shared.stop.load(Ordering::Relaxed)
            || c.shared.drop_generation.load(Ordering::SeqCst) != generation
        {
            break;
        }
        match rx.recv_timeout(Duration::from_millis(1)) {
            Ok(Ok(p)) => {
                if c.handle(p).is_err() {
                    break;
                }
            }
            Ok(Err(e)) => {
                log::info!("UR twin: RTDE connection {} closed: {e}", c.id);
                break;
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        if c.started && c.shared.clock == TwinClock::RealTime {
            let tick = c.shared.lock().ticks;
            if tick >= c.last_sent_tick + c.output_every_ticks && c.send_outputs().is_err() {
                break;
            }
        }
    }
    let _ = c.writer.shutdown(std::net::Shutdown::Both);
    let mut s = c.shared.lock();
    if s.input_owner == Some(c.id) {
        s.input_owner = None;
    }
}

impl Connection {
    fn send(&mut self, p: &ServerPacket) -> std::io::Result<()> {
        let bytes = p.encode().map_err(std::io::Error::other)?;
        self.writer.write_all(&bytes)
    }

    fn text(&mut self, level: MessageLevel, message: String) -> std::io::Result<()> {
        self.send(&ServerPacket::Text(TextMessage {
            message,
            source: "UR twin".into(),
            level,
        }))
    }

    fn send_outputs(&mut self) -> std::io::Result<()> {
        let Some(recipe) = &self.outputs else {
            return Ok(());
        };
        let (values, tick) = {
            let s = self.shared.lock();
            let values: Vec<_> = recipe
                .variables()
                .iter()
                .filter_map(|(name, _)| s.output_value(name))
                .collect();
            (values, s.ticks)
        };
        let payload = recipe.encode_values(&values).map_err(std::io::Error::other)?;
        self.last_sent_tick = tick;
        self.send(&ServerPacket::Data {
            recipe_id: recipe.id(),
            payload,
        })
    }

    /// A recipe of `variables` with `types` under a new id, when every variable was granted.
    fn grant(&mut self, variables: &[String], types: &[String]) -> Option<Recipe> {
        let recipe = accepted_recipe(self.next_recipe_id, variables, types)?;
        self.next_recipe_id = self.next_recipe_id.wrapping_add(1).max(1);
        Some(recipe)
    }

    fn handle(&mut self, p: ClientPacket) -> std::io::Result<()> {
        if !self.protocol_ok && !matches!(p, ClientPacket::RequestProtocolVersion(_)) {
            return self.text(MessageLevel::Error, "negotiate the protocol version first".into());
        }
        if !matches!(p, ClientPacket::Data { .. }) {
            std::thread::sleep(self.shared.reply_delay);
        }
        match p {
            ClientPacket::RequestProtocolVersion(v) => {
                self.protocol_ok = v == PROTOCOL_VERSION;
                self.send(&ServerPacket::ProtocolVersionAccepted(self.protocol_ok))
            }
            ClientPacket::GetUrControlVersion => {
                let v = self.shared.version;
                self.send(&ServerPacket::UrControlVersion(v))
            }
            ClientPacket::SetupOutputs {
                frequency_hz,
                variables,
            } => {
                let (types, rate_hz) = {
                    let s = self.shared.lock();
                    let types: Vec<String> = variables
                        .iter()
                        .map(|n| {
                            s.output_value(n)
                                .map_or("NOT_FOUND".into(), |v| v.var_type().name().into())
                        })
                        .collect();
                    (types, 1.0 / s.servo_period_secs())
                };
                let recipe = self.grant(&variables, &types);
                let recipe_id = recipe.as_ref().map_or(0, Recipe::id);
                if recipe.is_some() {
                    self.outputs = recipe;
                    // At the asked frequency, in whole servo ticks (at most the servo rate).
                    self.output_every_ticks = if frequency_hz > 0.0 && frequency_hz.is_finite() {
                        (rate_hz / frequency_hz).round().max(1.0) as u64
                    } else {
                        1
                    };
                }
                self.send(&ServerPacket::SetupOutputs { recipe_id, types })
            }
            ClientPacket::SetupInputs { variables } => {
                let types: Vec<String> = {
                    let mut s = self.shared.lock();
                    let owned_elsewhere = s.input_owner.is_some_and(|o| o != self.id);
                    let types: Vec<String> = variables
                        .iter()
                        .map(|n| match TwinState::input_type(n) {
                            None => "NOT_FOUND".to_owned(),
                            Some(_) if owned_elsewhere => "IN_USE".to_owned(),
                            Some(t) => t.name().to_owned(),
                        })
                        .collect();
                    if !owned_elsewhere && !variables.is_empty() && types.iter().all(|t| t != "NOT_FOUND") {
                        s.input_owner = Some(self.id);
                    }
                    types
                };
                let recipe = self.grant(&variables, &types);
                let recipe_id = recipe.as_ref().map_or(0, Recipe::id);
                if let Some(r) = recipe {
                    self.inputs.push(r);
                }
                self.send(&ServerPacket::SetupInputs { recipe_id, types })
            }
            ClientPacket::Start => {
                let ok = self.outputs.is_some();
                self.send(&ServerPacket::StartAccepted(ok))?;
                self.started = ok;
                if ok {
                    self.send_outputs()?;
                }
                Ok(())
            }
            ClientPacket::Pause => {
                self.started = false;
                self.send(&ServerPacket::PauseAccepted(true))
            }
            ClientPacket::Data { recipe_id, payload } => {
                let Some(recipe) = self.inputs.iter().find(|r| r.id() == recipe_id).cloned() else {
                    return self.text(MessageLevel::Error, format!("no input recipe {recipe_id}"));
                };
                match recipe.decode_values(&payload) {
                    Ok(values) => {
                        let step = self.shared.clock == TwinClock::Stepped;
                        {
                            let mut s = self.shared.lock();
                            for ((name, _), v) in recipe.variables().iter().zip(values) {
                                s.write_input(name, v);
                            }
                            if step {
                                s.tick();
                            }
                        }
                        if step && self.started {
                            self.send_outputs()?;
                        }
                        Ok(())
                    }
                    Err(e) => self.text(MessageLevel::Error, format!("bad input package: {e}")),
                }
            }
            ClientPacket::Text(t) => {
                log::info!(
                    "UR twin: client says ({:?}, {}): {}",
                    t.level,
                    t.source,
                    t.message
                );
                Ok(())
            }
        }
    }
}
