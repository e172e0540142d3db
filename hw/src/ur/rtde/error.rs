//! What can be wrong with RTDE bytes or an RTDE exchange.

use thiserror::Error;

/// An RTDE protocol error. Every decoding error names the field that was wrong.
#[derive(Debug, Error)]
pub enum RtdeError {
    /// A field needed more bytes than the packet had.
    #[error("RTDE packet truncated in `{field}`: needed {needed} byte(s), {available} left")]
    Truncated {
        /// The field being read.
        field: &'static str,
        /// Bytes it needs.
        needed: usize,
        /// Bytes that were left.
        available: usize,
    },
    /// A data package ended inside a recipe variable.
    #[error(
        "RTDE data package truncated in variable `{variable}`: needed {needed} byte(s), {available} left"
    )]
    TruncatedVariable {
        /// The recipe variable being read.
        variable: String,
        /// Bytes it needs.
        needed: usize,
        /// Bytes that were left.
        available: usize,
    },
    /// A field's value is impossible.
    #[error("malformed RTDE `{field}`: {reason}")]
    Malformed {
        /// The field.
        field: &'static str,
        /// Why.
        reason: String,
    },
    /// A package type byte this protocol does not have.
    #[error("unknown RTDE package type {0:#04x}")]
    UnknownPacketType(u8),
    /// A variable type name this codec does not know.
    #[error("unknown RTDE variable type `{0}`")]
    UnknownVarType(String),
    /// The controller refused a recipe variable (`NOT_FOUND`: it does not know it; `IN_USE`:
    /// another client writes it).
    #[error("the controller refused RTDE variable `{variable}`: {reason}")]
    RecipeRefused {
        /// The variable.
        variable: String,
        /// The controller's word for it.
        reason: String,
    },
    /// A data package of a recipe that was not set up.
    #[error("RTDE data package for recipe {got}, expected recipe {expected}")]
    UnknownRecipe {
        /// The recipe set up.
        expected: u8,
        /// The recipe received.
        got: u8,
    },
    /// Values that do not match the recipe.
    #[error("RTDE values do not match the recipe: {0}")]
    ValueMismatch(String),
    /// A packet too large for the u16 size field.
    #[error("RTDE packet of {bytes} bytes exceeds the 65535-byte limit")]
    TooLarge {
        /// Its size.
        bytes: usize,
    },
    /// The controller said no.
    #[error("the controller rejected {0}")]
    Rejected(&'static str),
    /// A reply of the wrong type.
    #[error("expected an RTDE {expected} reply, got {got}")]
    UnexpectedReply {
        /// What was awaited.
        expected: &'static str,
        /// What came.
        got: String,
    },
    /// The socket failed or timed out.
    #[error("RTDE connection {context}: {source}")]
    Io {
        /// What was being done.
        context: &'static str,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}

/// Result alias of the RTDE layer.
pub type RtdeResult<T> = Result<T, RtdeError>;
