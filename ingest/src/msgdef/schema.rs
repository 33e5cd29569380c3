//! A connection's definitions resolved into one compiled, self-contained [`Schema`]: every
//! nested type by index, wire sizes precomputed, ready for the decoders.

use super::registry::Registry;
use super::types::{Arity, BaseType, ConstantDef, Dialect, MsgDef, TypeName};
use std::collections::HashMap;

/// A primitive on the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Prim {
    Bool,
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
    /// ROS1 `time`: uint32 sec, uint32 nsec.
    Time,
    /// ROS1 `duration`: int32 sec, int32 nsec.
    Duration,
}

impl Prim {
    /// Bytes on the wire.
    pub const fn size(self) -> usize {
        match self {
            Prim::Bool | Prim::I8 | Prim::U8 => 1,
            Prim::I16 | Prim::U16 => 2,
            Prim::I32 | Prim::U32 | Prim::F32 => 4,
            Prim::I64 | Prim::U64 | Prim::F64 | Prim::Time | Prim::Duration => 8,
        }
    }

    /// CDR alignment (before the XCDR2 cap of 4).
    pub const fn align(self) -> usize {
        match self {
            Prim::Time | Prim::Duration => 4,
            p => p.size(),
        }
    }

    /// The ROS2 spelling of the primitive.
    pub const fn name(self) -> &'static str {
        match self {
            Prim::Bool => "bool",
            Prim::I8 => "int8",
            Prim::U8 => "uint8",
            Prim::I16 => "int16",
            Prim::U16 => "uint16",
            Prim::I32 => "int32",
            Prim::U32 => "uint32",
            Prim::I64 => "int64",
            Prim::U64 => "uint64",
            Prim::F32 => "float32",
            Prim::F64 => "float64",
            Prim::Time => "time",
            Prim::Duration => "duration",
        }
    }
}

/// What one element of a field is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Elem {
    Prim(Prim),
    /// A string, with its bound.
    String(Option<u32>),
    /// A wide string (UTF-16 code units on the wire in CDR).
    WString(Option<u32>),
    /// A nested message: index into [`Schema::types`].
    Struct(usize),
}

/// A field after resolution.
#[derive(Clone, Debug)]
pub struct CompiledField {
    pub name: String,
    pub elem: Elem,
    pub arity: Arity,
}

/// A message type after resolution.
#[derive(Clone, Debug)]
pub struct CompiledType {
    pub name: TypeName,
    pub fields: Vec<CompiledField>,
    pub constants: Vec<ConstantDef>,
    /// Exact ROS1 size when every field has a fixed size (primitives, fixed arrays of them).
    pub ros1_fixed_size: Option<usize>,
    /// CDR (XCDR1) element stride of an array of this type, by the phase (offset mod 8) at
    /// which the array's first element starts, when all elements then share one layout.
    pub cdr_strides: [Option<u32>; 8],
    /// Alignment of the first field, where CDR puts an element's start.
    pub cdr_first_align: usize,
    /// A lower bound of the wire size, used to reject absurd array lengths before allocating.
    pub min_size: usize,
}

/// Every type a connection needs, the root first.
#[derive(Clone, Debug)]
pub struct Schema {
    pub dialect: Dialect,
    pub types: Vec<CompiledType>,
}

/// A definition set that does not resolve.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SchemaError {
    #[error("no definition for {missing} (needed by {needed_by}); give it with --msg-path")]
    Missing { missing: String, needed_by: String },
    #[error("{type_name} contains itself through field {field}")]
    Recursive { type_name: String, field: String },
}

impl Schema {
    /// Resolves `root` using `carried` first (the definitions the file itself holds), then
    /// `fallback` (bundled and --msg-path definitions).
    pub fn compile(
        root: &TypeName,
        carried: &[MsgDef],
        fallback: &Registry,
        dialect: Dialect,
    ) -> Result<Schema, SchemaError> {
        let carried: HashMap<&TypeName, &MsgDef> = carried.iter().map(|d| (&d.name, d)).collect();
        let lookup = |name: &TypeName| -> Option<MsgDef> {
            carried
                .get(name)
                .map(|d| (*d).clone())
                .or_else(|| fallback.get(dialect, name).map(|d| (**d).clone()))
        };
        let mut builder = Builder {
            dialect,
            types: Vec::new(),
            index: HashMap::new(),
            stack: Vec::new(),
        };
        let root_def = lookup(root).ok_or_else(|| SchemaError::Missing {
            missing: root.to_string(),
            needed_by: "the connection".into(),
        })?;
        builder.add(root_def, &lookup)?;
        Ok(Schema {
            dialect,
            types: builder.types,
        })
    }

    /// The root type.
    pub fn root(&self) -> &CompiledType {
        &self.types[0]
    }

    /// The root type's name.
    pub fn root_name(&self) -> &TypeName {
        &self.types[0].name
    }

    /// A structural fingerprint: field names, element kinds and arities of every type, so that
    /// two schemas for the same type can be compared (used by typed views).
    pub fn shape(&self) -> String {
        let mut out = String::new();
        for t in &self.types {
            out.push_str(t.name.as_str());
            out.push('{');
            for f in &t.fields {
                let elem = match f.elem {
                    Elem::Prim(p) => p.name().to_string(),
                    Elem::String(_) => "string".into(),
                    Elem::WString(_) => "wstring".into(),
                    Elem::Struct(i) => self.types[i].name.to_string(),
                };
                out.push_str(&format!("{elem}{:?} {};", f.arity, f.name));
            }
            out.push('}');
        }
        out
    }
}

struct Builder {
    dialect: Dialect,
    types: Vec<CompiledType>,
    index: HashMap<TypeName, usize>,
    stack: Vec<TypeName>,
}

impl Builder {
    fn add(
        &mut self,
        def: MsgDef,
        lookup: &dyn Fn(&TypeName) -> Option<MsgDef>,
    ) -> Result<usize, SchemaError> {
        if let Some(&i) = self.index.get(&def.name) {
            return Ok(i);
        }
        let slot = self.types.len();
        self.index.insert(def.name.clone(), slot);
        self.types.push(CompiledType {
            name: def.name.clone(),
            fields: Vec::new(),
            constants: def.constants.clone(),
            ros1_fixed_size: None,
            cdr_strides: [None; 8],
            cdr_first_align: 1,
            min_size: 0,
        });
        self.stack.push(def.name.clone());
        let mut fields = Vec::with_capacity(def.fields.len());
        for f in &def.fields {
            let elem = match &f.base {
                BaseType::Complex(name) => {
                    if self.stack.contains(name) {
                        return Err(SchemaError::Recursive {
                            type_name: name.to_string(),
                            field: f.name.clone(),
                        });
                    }
                    let nested = lookup(name).ok_or_else(|| SchemaError::Missing {
                        missing: name.to_string(),
                        needed_by: format!("{}.{}", def.name, f.name),
                    })?;
                    Elem::Struct(self.add(nested, lookup)?)
                }
                other => prim_elem(other, self.dialect),
            };
            fields.push(CompiledField {
                name: f.name.clone(),
                elem,
                arity: f.arity,
            });
        }
        self.stack.pop();
        let ros1_fixed_size = ros1_fixed(&fields, &self.types);
        let cdr_strides = cdr_strides(&fields, &self.types);
        let cdr_first_align = first_align(&fields, &self.types);
        let min_size = min_size(&fields, &self.types);
        let t = &mut self.types[slot];
        t.fields = fields;
        t.ros1_fixed_size = ros1_fixed_size;
        t.cdr_strides = cdr_strides;
        t.cdr_first_align = cdr_first_align;
        t.min_size = min_size;
        Ok(slot)
    }
}

fn prim_elem(base: &BaseType, dialect: Dialect) -> Elem {
    Elem::Prim(match base {
        BaseType::Bool => Prim::Bool,
        BaseType::Byte => match dialect {
            Dialect::Ros1 => Prim::I8,
            Dialect::Ros2 => Prim::U8,
        },
        BaseType::Char | BaseType::UInt8 => Prim::U8,
        BaseType::Int8 => Prim::I8,
        BaseType::Int16 => Prim::I16,
        BaseType::UInt16 => Prim::U16,
        BaseType::Int32 => Prim::I32,
        BaseType::UInt32 => Prim::U32,
        BaseType::Int64 => Prim::I64,
        BaseType::UInt64 => Prim::U64,
        BaseType::Float32 => Prim::F32,
        BaseType::Float64 => Prim::F64,
        BaseType::Time => Prim::Time,
        BaseType::Duration => Prim::Duration,
        BaseType::String(b) => return Elem::String(*b),
        BaseType::WString(b) => return Elem::WString(*b),
        BaseType::Complex(_) => unreachable_complex(),
    })
}

#[cold]
fn unreachable_complex() -> Prim {
    // Complex types are resolved by the caller before prim_elem is reached.
    Prim::U8
}

fn ros1_fixed(fields: &[CompiledField], types: &[CompiledType]) -> Option<usize> {
    let mut size = 0usize;
    for f in fields {
        let one = match f.elem {
            Elem::Prim(p) => p.size(),
            // Arrays of empty elements are not packed: their decoding counts every element.
            Elem::Struct(i) if types[i].min_size == 0 && f.arity != Arity::Single => return None,
            Elem::Struct(i) => types[i].ros1_fixed_size?,
            Elem::String(_) | Elem::WString(_) => return None,
        };
        // A size beyond the address space is no fixed size (decoding then bounds each element).
        size = size.checked_add(match f.arity {
            Arity::Single => one,
            Arity::Fixed(n) => one.checked_mul(n as usize)?,
            Arity::Dynamic | Arity::Bounded(_) => return None,
        })?;
    }
    Some(size)
}

/// Simulates the CDR (XCDR1) layout of one element starting at absolute `offset`; the end
/// offset, or None when the size is not fixed (or not representable). `memo` holds the size of
/// one element of a nested type by its start phase: the layout depends only on the offset
/// modulo 8, so a fixed array of n elements takes a few simulated elements, not n.
fn sim_cdr(
    fields: &[CompiledField],
    types: &[CompiledType],
    mut offset: usize,
    memo: &mut HashMap<(usize, usize), Option<usize>>,
) -> Option<usize> {
    for f in fields {
        let count = match f.arity {
            Arity::Single => 1,
            Arity::Fixed(n) => n as usize,
            Arity::Dynamic | Arity::Bounded(_) => return None,
        };
        match f.elem {
            Elem::Prim(p) => {
                if count > 0 {
                    offset = offset
                        .div_ceil(p.align())
                        .checked_mul(p.align())?
                        .checked_add(p.size().checked_mul(count)?)?;
                }
            }
            // Arrays of empty elements are not packed (see ros1_fixed).
            Elem::Struct(i) if types[i].min_size == 0 && f.arity != Arity::Single => return None,
            Elem::Struct(i) => {
                let mut size_at = |offset: usize| -> Option<usize> {
                    let key = (i, offset % 8);
                    if let Some(&size) = memo.get(&key) {
                        return size;
                    }
                    let size =
                        sim_cdr(&types[i].fields, types, offset % 8, memo).map(|e| e - offset % 8);
                    memo.insert(key, size);
                    size
                };
                // Element k starts at a phase that repeats within 8 elements: simulate up to
                // the first repeat, then advance whole periods at once.
                let mut seen: [Option<(usize, usize)>; 8] = [None; 8];
                let mut done = 0usize;
                while done < count {
                    if let Some((k, at)) = seen[offset % 8] {
                        let period = done - k;
                        let cycles = (count - done) / period;
                        offset = offset.checked_add((offset - at).checked_mul(cycles)?)?;
                        done += cycles * period;
                        seen = [None; 8];
                        if done == count {
                            break;
                        }
                    }
                    seen[offset % 8] = Some((done, offset));
                    offset = offset.checked_add(size_at(offset)?)?;
                    done += 1;
                }
            }
            Elem::String(_) | Elem::WString(_) => return None,
        }
    }
    Some(offset)
}

fn first_align(fields: &[CompiledField], types: &[CompiledType]) -> usize {
    for f in fields {
        if f.arity == Arity::Fixed(0) {
            continue;
        }
        return match f.elem {
            Elem::Prim(p) => p.align(),
            Elem::Struct(i) => first_align(&types[i].fields, types),
            Elem::String(_) | Elem::WString(_) => 4,
        };
    }
    1
}

fn max_align(fields: &[CompiledField], types: &[CompiledType]) -> usize {
    fields
        .iter()
        .map(|f| match f.elem {
            Elem::Prim(p) => p.align(),
            Elem::Struct(i) => max_align(&types[i].fields, types),
            Elem::String(_) | Elem::WString(_) => 4,
        })
        .max()
        .unwrap_or(1)
}

/// For each start phase (offset mod 8) of an array element, the element stride when every
/// element of the array then has the same layout (the next element starts at the same phase
/// modulo the largest alignment inside).
fn cdr_strides(fields: &[CompiledField], types: &[CompiledType]) -> [Option<u32>; 8] {
    let mut strides = [None; 8];
    let fa = first_align(fields, types);
    let ma = max_align(fields, types);
    for (phase, slot) in strides.iter_mut().enumerate() {
        if phase % fa != 0 {
            continue;
        }
        let Some(end) = sim_cdr(fields, types, phase, &mut HashMap::new()) else {
            continue;
        };
        let Some(next) = end.div_ceil(fa).checked_mul(fa) else {
            continue;
        };
        let stride = next - phase;
        if next % ma == phase % ma {
            *slot = u32::try_from(stride).ok();
        }
    }
    strides
}

fn min_size(fields: &[CompiledField], types: &[CompiledType]) -> usize {
    fields
        .iter()
        .map(|f| {
            let one = match f.elem {
                Elem::Prim(p) => p.size(),
                Elem::String(_) | Elem::WString(_) => 4,
                Elem::Struct(i) => types[i].min_size,
            };
            match f.arity {
                Arity::Single => one,
                Arity::Fixed(n) => one.saturating_mul(n as usize),
                Arity::Dynamic | Arity::Bounded(_) => 4,
            }
        })
        .fold(0usize, usize::saturating_add)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn name(s: &str) -> TypeName {
        TypeName::parse(s).expect("valid")
    }

    #[test]
    fn compiles_pointcloud_from_bundled() {
        let reg = Registry::bundled();
        let s = Schema::compile(
            &name("sensor_msgs/msg/PointCloud2"),
            &[],
            &reg,
            Dialect::Ros2,
        )
        .expect("compiles");
        assert_eq!(s.root().fields.len(), 9);
        let time = s
            .types
            .iter()
            .find(|t| t.name.short() == "Time")
            .expect("time");
        assert_eq!(
            time.cdr_strides,
            [Some(8), None, None, None, Some(8), None, None, None]
        );
        let s1 = Schema::compile(
            &name("livox_ros_driver2/CustomMsg"),
            &[],
            &reg,
            Dialect::Ros1,
        )
        .expect("compiles");
        let point = s1
            .types
            .iter()
            .find(|t| t.name.short() == "CustomPoint")
            .expect("point");
        assert_eq!(point.ros1_fixed_size, Some(19));
        let s2 = Schema::compile(
            &name("livox_ros_driver2/CustomMsg"),
            &[],
            &reg,
            Dialect::Ros2,
        )
        .expect("compiles");
        let point = s2
            .types
            .iter()
            .find(|t| t.name.short() == "CustomPoint")
            .expect("point");
        assert_eq!(point.cdr_strides[0], Some(20));
        assert_eq!(point.cdr_strides[4], Some(20));
        // A struct {uint8, float64} shifts its padding with the phase: phase 1 is not aligned.
        let def =
            super::super::parse_msg(&name("p/msg/A"), "uint8 a\nfloat64 b\n", Dialect::Ros2, 1)
                .expect("parses");
        let s3 = Schema::compile(&name("p/msg/A"), &[def], &reg, Dialect::Ros2).expect("compiles");
        assert_eq!(s3.root().cdr_strides[0], Some(16));
        assert_eq!(s3.root().cdr_strides[1], None);
        assert_eq!(s3.root().cdr_strides[4], None);
    }

    #[test]
    fn missing_types_are_named() {
        let reg = Registry::empty();
        let def =
            super::super::parse_msg(&name("p/msg/A"), "q/B b\n", Dialect::Ros2, 1).expect("parses");
        let err =
            Schema::compile(&name("p/msg/A"), &[def], &reg, Dialect::Ros2).expect_err("missing");
        assert_eq!(
            err,
            SchemaError::Missing {
                missing: "q/msg/B".into(),
                needed_by: "p/msg/A.b".into()
            }
        );
    }
}
