//! RTDE variable types, values and recipes.

use super::error::{RtdeError, RtdeResult};
use super::reader::Reader;

/// The type of an RTDE variable, as the controller names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    /// `BOOL`, one byte.
    Bool,
    /// `UINT8`.
    Uint8,
    /// `UINT32`.
    Uint32,
    /// `UINT64`.
    Uint64,
    /// `INT32`.
    Int32,
    /// `DOUBLE`.
    Double,
    /// `VECTOR3D`: three doubles.
    Vector3d,
    /// `VECTOR6D`: six doubles.
    Vector6d,
    /// `VECTOR6INT32`.
    Vector6Int32,
    /// `VECTOR6UINT32`.
    Vector6Uint32,
}

impl VarType {
    /// Parse the controller's name of a type.
    pub fn from_name(name: &str) -> RtdeResult<Self> {
        Ok(match name {
            "BOOL" => Self::Bool,
            "UINT8" => Self::Uint8,
            "UINT32" => Self::Uint32,
            "UINT64" => Self::Uint64,
            "INT32" => Self::Int32,
            "DOUBLE" => Self::Double,
            "VECTOR3D" => Self::Vector3d,
            "VECTOR6D" => Self::Vector6d,
            "VECTOR6INT32" => Self::Vector6Int32,
            "VECTOR6UINT32" => Self::Vector6Uint32,
            other => return Err(RtdeError::UnknownVarType(other.to_owned())),
        })
    }

    /// The controller's name of the type.
    pub fn name(self) -> &'static str {
        match self {
            Self::Bool => "BOOL",
            Self::Uint8 => "UINT8",
            Self::Uint32 => "UINT32",
            Self::Uint64 => "UINT64",
            Self::Int32 => "INT32",
            Self::Double => "DOUBLE",
            Self::Vector3d => "VECTOR3D",
            Self::Vector6d => "VECTOR6D",
            Self::Vector6Int32 => "VECTOR6INT32",
            Self::Vector6Uint32 => "VECTOR6UINT32",
        }
    }

    /// Bytes of one value on the wire.
    pub fn size_bytes(self) -> usize {
        match self {
            Self::Bool | Self::Uint8 => 1,
            Self::Uint32 | Self::Int32 => 4,
            Self::Uint64 | Self::Double => 8,
            Self::Vector3d => 24,
            Self::Vector6d => 48,
            Self::Vector6Int32 | Self::Vector6Uint32 => 24,
        }
    }
}

/// One value of a data package.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// `BOOL`.
    Bool(bool),
    /// `UINT8`.
    Uint8(u8),
    /// `UINT32`.
    Uint32(u32),
    /// `UINT64`.
    Uint64(u64),
    /// `INT32`.
    Int32(i32),
    /// `DOUBLE`.
    Double(f64),
    /// `VECTOR3D`.
    Vector3d([f64; 3]),
    /// `VECTOR6D`.
    Vector6d([f64; 6]),
    /// `VECTOR6INT32`.
    Vector6Int32([i32; 6]),
    /// `VECTOR6UINT32`.
    Vector6Uint32([u32; 6]),
}

impl Value {
    /// Its type.
    pub fn var_type(&self) -> VarType {
        match self {
            Self::Bool(_) => VarType::Bool,
            Self::Uint8(_) => VarType::Uint8,
            Self::Uint32(_) => VarType::Uint32,
            Self::Uint64(_) => VarType::Uint64,
            Self::Int32(_) => VarType::Int32,
            Self::Double(_) => VarType::Double,
            Self::Vector3d(_) => VarType::Vector3d,
            Self::Vector6d(_) => VarType::Vector6d,
            Self::Vector6Int32(_) => VarType::Vector6Int32,
            Self::Vector6Uint32(_) => VarType::Vector6Uint32,
        }
    }

    fn encode(&self, out: &mut Vec<u8>) {
        match self {
            Self::Bool(b) => out.push(u8::from(*b)),
            Self::Uint8(x) => out.push(*x),
            Self::Uint32(x) => out.extend_from_slice(&x.to_be_bytes()),
            Self::Uint64(x) => out.extend_from_slice(&x.to_be_bytes()),
            Self::Int32(x) => out.extend_from_slice(&x.to_be_bytes()),
            Self::Double(x) => out.extend_from_slice(&x.to_be_bytes()),
            Self::Vector3d(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
            Self::Vector6d(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
            Self::Vector6Int32(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
            Self::Vector6Uint32(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
        }
    }

    fn decode(t: VarType, r: &mut Reader<'_>, field: &'static str) -> RtdeResult<Self> {
        fn f64s<const N: usize>(r: &mut Reader<'_>, field: &'static str) -> RtdeResult<[f64; N]> {
            let mut v = [0.0; N];
            for x in &mut v {
                *x = f64::from_be_bytes(r.array(field)?);
            }
            Ok(v)
        }
        Ok(match t {
            VarType::Bool => Self::Bool(r.u8(field)? != 0),
            VarType::Uint8 => Self::Uint8(r.u8(field)?),
            VarType::Uint32 => Self::Uint32(u32::from_be_bytes(r.array(field)?)),
            VarType::Uint64 => Self::Uint64(u64::from_be_bytes(r.array(field)?)),
            VarType::Int32 => Self::Int32(i32::from_be_bytes(r.array(field)?)),
            VarType::Double => Self::Double(f64::from_be_bytes(r.array(field)?)),
            VarType::Vector3d => Self::Vector3d(f64s::<3>(r, field)?),
            VarType::Vector6d => Self::Vector6d(f64s::<6>(r, field)?),
            VarType::Vector6Int32 => {
                let mut v = [0i32; 6];
                for x in &mut v {
                    *x = i32::from_be_bytes(r.array(field)?);
                }
                Self::Vector6Int32(v)
            }
            VarType::Vector6Uint32 => {
                let mut v = [0u32; 6];
                for x in &mut v {
                    *x = u32::from_be_bytes(r.array(field)?);
                }
                Self::Vector6Uint32(v)
            }
        })
    }

    /// The value as a double, for numeric scalars.
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Self::Bool(b) => Some(f64::from(u8::from(b))),
            Self::Uint8(x) => Some(f64::from(x)),
            Self::Uint32(x) => Some(f64::from(x)),
            Self::Uint64(x) => Some(x as f64),
            Self::Int32(x) => Some(f64::from(x)),
            Self::Double(x) => Some(x),
            _ => None,
        }
    }

    /// The value as an integer, for integer scalars.
    pub fn as_i64(&self) -> Option<i64> {
        match *self {
            Self::Bool(b) => Some(i64::from(b)),
            Self::Uint8(x) => Some(i64::from(x)),
            Self::Uint32(x) => Some(i64::from(x)),
            Self::Int32(x) => Some(i64::from(x)),
            Self::Uint64(x) => i64::try_from(x).ok(),
            _ => None,
        }
    }

    /// The value as six doubles, for `VECTOR6D`.
    pub fn as_vector6d(&self) -> Option<[f64; 6]> {
        match *self {
            Self::Vector6d(v) => Some(v),
            _ => None,
        }
    }
}

/// A recipe the controller accepted: its id and its variables with their types.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recipe {
    id: u8,
    variables: Vec<(String, VarType)>,
}

impl Recipe {
    /// A recipe of named, typed variables.
    pub fn new(id: u8, variables: Vec<(String, VarType)>) -> Self {
        Self { id, variables }
    }

    /// Its id.
    pub fn id(&self) -> u8 {
        self.id
    }

    /// Its variables.
    pub fn variables(&self) -> &[(String, VarType)] {
        &self.variables
    }

    /// Position of a variable.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|(n, _)| n == name)
    }

    /// Bytes of a data package's values.
    pub fn payload_bytes(&self) -> usize {
        self.variables.iter().map(|(_, t)| t.size_bytes()).sum()
    }

    /// Encode values in the recipe's order and types.
    pub fn encode_values(&self, values: &[Value]) -> RtdeResult<Vec<u8>> {
        if values.len() != self.variables.len() {
            return Err(RtdeError::ValueMismatch(format!(
                "{} values for {} variables",
                values.len(),
                self.variables.len()
            )));
        }
        let mut out = Vec::with_capacity(self.payload_bytes());
        for ((name, t), v) in self.variables.iter().zip(values) {
            if v.var_type() != *t {
                return Err(RtdeError::ValueMismatch(format!(
                    "`{name}` is {}, got a {}",
                    t.name(),
                    v.var_type().name()
                )));
            }
            v.encode(&mut out);
        }
        Ok(out)
    }

    /// Decode a data package's values (the payload after the recipe id).
    pub fn decode_values(&self, payload: &[u8]) -> RtdeResult<Vec<Value>> {
        let mut r = Reader::new(payload);
        let mut out = Vec::with_capacity(self.variables.len());
        for (name, t) in &self.variables {
            let v = Value::decode(*t, &mut r, "data package value").map_err(|e| match e {
                RtdeError::Truncated {
                    needed, available, ..
                } => RtdeError::TruncatedVariable {
                    variable: name.clone(),
                    needed,
                    available,
                },
                other => other,
            })?;
            out.push(v);
        }
        r.finish("data package")?;
        Ok(out)
    }
}
