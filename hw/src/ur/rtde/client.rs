//! An RTDE client over TCP: version negotiation, recipes, start / pause, data packages.

use std::io::{BufRead, BufReader, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::Duration;

use super::codec::{
    ClientPacket, ControllerVersion, PROTOCOL_VERSION, ServerPacket, TextMessage, recipe_from_reply,
};
use super::error::{RtdeError, RtdeResult};
use super::read_frame;
use super::types::{Recipe, Value};

/// A connected RTDE client.
#[derive(Debug)]
pub struct RtdeClient {
    reader: BufReader<TcpStream>,
    writer: TcpStream,
    output: Option<Recipe>,
    input: Option<Recipe>,
    messages: Vec<TextMessage>,
}

fn io(context: &'static str) -> impl FnOnce(std::io::Error) -> RtdeError {
    move |source| RtdeError::Io { context, source }
}

impl RtdeClient {
    /// Connect; `timeout` bounds the connection and every later read.
    pub fn connect(addr: impl ToSocketAddrs, timeout: Duration) -> RtdeResult<Self> {
        let addrs: Vec<SocketAddr> = addr
            .to_socket_addrs()
            .map_err(io("resolving the address"))?
            .collect();
        let mut last = None;
        for a in addrs {
            match TcpStream::connect_timeout(&a, timeout) {
                Ok(stream) => {
                    stream.set_nodelay(true).map_err(io("setting TCP_NODELAY"))?;
                    stream
                        .set_read_timeout(Some(timeout))
                        .map_err(io("setting the read timeout"))?;
                    let writer = stream.try_clone().map_err(io("cloning the socket"))?;
                    return Ok(Self {
                        reader: BufReader::new(stream),
                        writer,
                        output: None,
                        input: None,
                        messages: Vec::new(),
                    });
                }
                Err(e) => last = Some(e),
            }
        }
        Err(RtdeError::Io {
            context: "connecting",
            source: last.unwrap_or_else(|| std::io::Error::other("the address resolved to nothing")),
        })
    }

    fn send(&mut self, p: &ClientPacket) -> RtdeResult<()> {
        let bytes = p.encode()?;
        self.writer.write_all(&bytes).map_err(io("sending"))
    }

    /// The next packet that is not a text message (those are kept, see [`Self::take_messages`]).
    fn next(&mut self) -> RtdeResult<ServerPacket> {
        loop {
            let frame = read_frame(&mut self.reader)?;
            match ServerPacket::decode(&frame)? {
                ServerPacket::Text(t) => {
                    log::info!("controller says ({:?}, {}): {}", t.level, t.source, t.message);
                    self.messages.push(t);
                }
                other => return Ok(other),
            }
        }
    }

    /// Wait for a reply, skipping data packages still in flight.
    fn reply(
        &mut self,
        expected: &'static str,
        pick: impl Fn(&ServerPacket) -> bool,
    ) -> RtdeResult<ServerPacket> {
        for _ in 0..10_000 {
            let p = self.next()?;
            if pick(&p) {
                return Ok(p);
            }
            if !matches!(p, ServerPacket::Data { .. }) {
                return Err(RtdeError::UnexpectedReply {
                    expected,
                    got: format!("{p:?}"),
                });
            }
        }
        Err(RtdeError::UnexpectedReply {
            expected,
            got: "only data packages".into(),
        })
    }

    /// Negotiate protocol version 2.
    pub fn negotiate_protocol_version(&mut self) -> RtdeResult<()> {
        self.send(&ClientPacket::RequestProtocolVersion(PROTOCOL_VERSION))?;
        match self.reply("protocol version", |p| {
            matches!(p, ServerPacket::ProtocolVersionAccepted(_))
        })? {
            ServerPacket::ProtocolVersionAccepted(true) => Ok(()),
            _ => Err(RtdeError::Rejected("protocol version 2")),
        }
    }

    /// The controller's software version.
    pub fn controller_version(&mut self) -> RtdeResult<ControllerVersion> {
        self.send(&ClientPacket::GetUrControlVersion)?;
        match self.reply("controller version", |p| {
            matches!(p, ServerPacket::UrControlVersion(_))
        })? {
            ServerPacket::UrControlVersion(v) => Ok(v),
            _ => unreachable!("reply() returns only what pick accepts"),
        }
    }

    /// Set up the output recipe; a variable the controller does not know is an error naming it.
    pub fn setup_outputs(&mut self, frequency_hz: f64, variables: &[&str]) -> RtdeResult<Recipe> {
        let variables: Vec<String> = variables.iter().map(|s| (*s).to_owned()).collect();
        self.send(&ClientPacket::SetupOutputs {
            frequency_hz,
            variables: variables.clone(),
        })?;
        match self.reply("output setup", |p| matches!(p, ServerPacket::SetupOutputs { .. }))? {
            ServerPacket::SetupOutputs { recipe_id, types } => {
                let recipe = recipe_from_reply(recipe_id, &variables, &types)?;
                self.output = Some(recipe.clone());
                Ok(recipe)
            }
            _ => unreachable!("reply() returns only what pick accepts"),
        }
    }

    /// Set up the input recipe.
    pub fn setup_inputs(&mut self, variables: &[&str]) -> RtdeResult<Recipe> {
        let variables: Vec<String> = variables.iter().map(|s| (*s).to_owned()).collect();
        self.send(&ClientPacket::SetupInputs {
            variables: variables.clone(),
        })?;
        match self.reply("input setup", |p| matches!(p, ServerPacket::SetupInputs { .. }))? {
            ServerPacket::SetupInputs { recipe_id, types } => {
                let recipe = recipe_from_reply(recipe_id, &variables, &types)?;
                self.input = Some(recipe.clone());
                Ok(recipe)
            }
            _ => unreachable!("reply() returns only what pick accepts"),
        }
    }

    /// Start the data synchronisation.
    pub fn start(&mut self) -> RtdeResult<()> {
        self.send(&ClientPacket::Start)?;
        match self.reply("start", |p| matches!(p, ServerPacket::StartAccepted(_)))? {
            ServerPacket::StartAccepted(true) => Ok(()),
            _ => Err(RtdeError::Rejected("start")),
        }
    }

    /// Pause it.
    pub fn pause(&mut self) -> RtdeResult<()> {
        self.send(&ClientPacket::Pause)?;
        match self.reply("pause", |p| matches!(p, ServerPacket::PauseAccepted(_)))? {
            ServerPacket::PauseAccepted(true) => Ok(()),
            _ => Err(RtdeError::Rejected("pause")),
        }
    }

    /// Write the input recipe's values.
    pub fn send_inputs(&mut self, values: &[Value]) -> RtdeResult<()> {
        let recipe = self
            .input
            .as_ref()
            .ok_or(RtdeError::Rejected("inputs before an input recipe"))?;
        let payload = recipe.encode_values(values)?;
        let p = ClientPacket::Data {
            recipe_id: recipe.id(),
            payload,
        };
        self.send(&p)
    }

    /// The next output data package's values.
    pub fn receive_outputs(&mut self) -> RtdeResult<Vec<Value>> {
        let expected = self
            .output
            .as_ref()
            .map(Recipe::id)
            .ok_or(RtdeError::Rejected("outputs before an output recipe"))?;
        match self.next()? {
            ServerPacket::Data { recipe_id, payload } => {
                if recipe_id != expected {
                    return Err(RtdeError::UnknownRecipe {
                        expected,
                        got: recipe_id,
                    });
                }
                self.output.as_ref().map_or_else(
                    || Err(RtdeError::Rejected("outputs before an output recipe")),
                    |r| r.decode_values(&payload),
                )
            }
            other => Err(RtdeError::UnexpectedReply {
                expected: "data package",
                got: format!("{other:?}"),
            }),
        }
    }

    /// Read every output package already waiting and return the newest (`None`: none was
    /// waiting). A host that fell behind acts on the controller's present state, not on a
    /// queue of old ones.
    pub fn newest_waiting_outputs(&mut self) -> RtdeResult<Option<Vec<Value>>> {
        let mut newest = None;
        loop {
            if self.reader.buffer().is_empty() {
                self.writer
                    .set_nonblocking(true)
                    .map_err(io("polling the socket"))?;
                let filled = self.reader.fill_buf().map(|b| b.len());
                self.writer
                    .set_nonblocking(false)
                    .map_err(io("polling the socket"))?;
                match filled {
                    Ok(0) => {
                        return Err(RtdeError::Io {
                            context: "reading",
                            source: std::io::Error::from(std::io::ErrorKind::UnexpectedEof),
                        });
                    }
                    Ok(_) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => return Ok(newest),
                    Err(e) => {
                        return Err(RtdeError::Io {
                            context: "reading",
                            source: e,
                        });
                    }
                }
            }
            // A frame has begun: the rest follows at once.
            newest = Some(self.receive_outputs()?);
        }
    }

    /// Text messages the controller sent so far (taken out).
    pub fn take_messages(&mut self) -> Vec<TextMessage> {
        std::mem::take(&mut self.messages)
    }

    /// Close the connection.
    pub fn shutdown(&self) {
        let _ = self.writer.shutdown(std::net::Shutdown::Both);
    }
}
