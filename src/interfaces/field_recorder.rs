//! A serde serializer that records the top-level field names of a struct and the kind of each
//! field (`float64`, `uint64`, `bool`, `string`, ... or a nested struct's name; a sequence is its
//! first element's kind followed by `[]`, or `?[]` when empty), so a test can compare a Rust
//! struct with its `.msg` file without listing the fields a second time.

use serde::ser::{self, Impossible, Serialize};

/// Field names and kinds of `value`'s top-level struct, in serialization order.
pub fn record_fields<T: Serialize>(value: &T) -> Vec<(String, String)> {
    let mut recorder = Recorder::default();
    value
        .serialize(&mut recorder)
        .expect("recording a struct's fields cannot fail");
    recorder.fields
}

#[derive(Default)]
struct Recorder {
    fields: Vec<(String, String)>,
}

#[derive(Debug)]
struct Unsupported(String);

impl std::fmt::Display for Unsupported {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for Unsupported {}
impl ser::Error for Unsupported {
    fn custom<M: std::fmt::Display>(msg: M) -> Self {
        Unsupported(msg.to_string())
    }
}

fn unsupported<T>(what: &str) -> Result<T, Unsupported> {
    Err(Unsupported(format!("{what} is not a .msg field type")))
}

impl ser::Serializer for &mut Recorder {
    type Ok = ();
    type Error = Unsupported;
    type SerializeSeq = Impossible<(), Unsupported>;
    type SerializeTuple = Impossible<(), Unsupported>;
    type SerializeTupleStruct = Impossible<(), Unsupported>;
    type SerializeTupleVariant = Impossible<(), Unsupported>;
    type SerializeMap = Impossible<(), Unsupported>;
    type SerializeStruct = Self;
    type SerializeStructVariant = Impossible<(), Unsupported>;

    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, Unsupported> {
        Ok(self)
    }
    fn serialize_bool(self, _: bool) -> Result<(), Unsupported> {
        unsupported("a bare bool")
    }
    fn serialize_i8(self, _: i8) -> Result<(), Unsupported> {
        unsupported("a bare i8")
    }
    fn serialize_i16(self, _: i16) -> Result<(), Unsupported> {
        unsupported("a bare i16")
    }
    fn serialize_i32(self, _: i32) -> Result<(), Unsupported> {
        unsupported("a bare i32")
    }
    fn serialize_i64(self, _: i64) -> Result<(), Unsupported> {
        unsupported("a bare i64")
    }
    fn serialize_u8(self, _: u8) -> Result<(), Unsupported> {
        unsupported("a bare u8")
    }
    fn serialize_u16(self, _: u16) -> Result<(), Unsupported> {
        unsupported("a bare u16")
    }
    fn serialize_u32(self, _: u32) -> Result<(), Unsupported> {
        unsupported("a bare u32")
    }
    fn serialize_u64(self, _: u64) -> Result<(), Unsupported> {
        unsupported("a bare u64")
    }
    fn serialize_f32(self, _: f32) -> Result<(), Unsupported> {
        unsupported("a bare f32")
    }
    fn serialize_f64(self, _: f64) -> Result<(), Unsupported> {
        unsupported("a bare f64")
    }
    fn serialize_char(self, _: char) -> Result<(), Unsupported> {
        unsupported("char")
    }
    fn serialize_str(self, _: &str) -> Result<(), Unsupported> {
        unsupported("a bare string")
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<(), Unsupported> {
        unsupported("bytes")
    }
    fn serialize_none(self) -> Result<(), Unsupported> {
        unsupported("Option")
    }
    fn serialize_some<T: ?Sized + Serialize>(self, _: &T) -> Result<(), Unsupported> {
        unsupported("Option")
    }
    fn serialize_unit(self) -> Result<(), Unsupported> {
        unsupported("()")
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), Unsupported> {
        unsupported("a unit struct")
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<(), Unsupported> {
        unsupported("an enum")
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: &T,
    ) -> Result<(), Unsupported> {
        unsupported("a newtype")
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<(), Unsupported> {
        unsupported("an enum")
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Self::SerializeSeq, Unsupported> {
        unsupported("a sequence")
    }
    fn serialize_tuple(self, _: usize) -> Result<Self::SerializeTuple, Unsupported> {
        unsupported("a tuple")
    }
    fn serialize_tuple_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, Unsupported> {
        unsupported("a tuple struct")
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, Unsupported> {
        unsupported("an enum")
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, Unsupported> {
        unsupported("a map")
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, Unsupported> {
        unsupported("an enum")
    }
}

impl ser::SerializeStruct for &mut Recorder {
    type Ok = ();
    type Error = Unsupported;

    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), Unsupported> {
        let kind = value.serialize(KindOf)?;
        self.fields.push((key.to_string(), kind));
        Ok(())
    }
    fn end(self) -> Result<(), Unsupported> {
        Ok(())
    }
}

/// Names the `.msg` type of one field value.
struct KindOf;

impl ser::Serializer for KindOf {
    type Ok = String;
    type Error = Unsupported;
    type SerializeSeq = SequenceKind;
    type SerializeTuple = Impossible<String, Unsupported>;
    type SerializeTupleStruct = Impossible<String, Unsupported>;
    type SerializeTupleVariant = Impossible<String, Unsupported>;
    type SerializeMap = Impossible<String, Unsupported>;
    type SerializeStruct = NamedStruct;
    type SerializeStructVariant = Impossible<String, Unsupported>;

    fn serialize_bool(self, _: bool) -> Result<String, Unsupported> {
        Ok("bool".into())
    }
    fn serialize_i8(self, _: i8) -> Result<String, Unsupported> {
        Ok("int8".into())
    }
    fn serialize_i16(self, _: i16) -> Result<String, Unsupported> {
        Ok("int16".into())
    }
    fn serialize_i32(self, _: i32) -> Result<String, Unsupported> {
        Ok("int32".into())
    }
    fn serialize_i64(self, _: i64) -> Result<String, Unsupported> {
        Ok("int64".into())
    }
    fn serialize_u8(self, _: u8) -> Result<String, Unsupported> {
        Ok("uint8".into())
    }
    fn serialize_u16(self, _: u16) -> Result<String, Unsupported> {
        Ok("uint16".into())
    }
    fn serialize_u32(self, _: u32) -> Result<String, Unsupported> {
        Ok("uint32".into())
    }
    fn serialize_u64(self, _: u64) -> Result<String, Unsupported> {
        Ok("uint64".into())
    }
    fn serialize_f32(self, _: f32) -> Result<String, Unsupported> {
        Ok("float32".into())
    }
    fn serialize_f64(self, _: f64) -> Result<String, Unsupported> {
        Ok("float64".into())
    }
    fn serialize_char(self, _: char) -> Result<String, Unsupported> {
        unsupported("char")
    }
    fn serialize_str(self, _: &str) -> Result<String, Unsupported> {
        Ok("string".into())
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<String, Unsupported> {
        unsupported("bytes")
    }
    fn serialize_none(self) -> Result<String, Unsupported> {
        unsupported("Option")
    }
    fn serialize_some<T: ?Sized + Serialize>(self, _: &T) -> Result<String, Unsupported> {
        unsupported("Option")
    }
    fn serialize_unit(self) -> Result<String, Unsupported> {
        unsupported("()")
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<String, Unsupported> {
        unsupported("a unit struct")
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<String, Unsupported> {
        unsupported("an enum")
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: &T,
    ) -> Result<String, Unsupported> {
        unsupported("a newtype")
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<String, Unsupported> {
        unsupported("an enum")
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<SequenceKind, Unsupported> {
        Ok(SequenceKind(None))
    }
    fn serialize_tuple(self, _: usize) -> Result<Self::SerializeTuple, Unsupported> {
        unsupported("a tuple")
    }
    fn serialize_tuple_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, Unsupported> {
        unsupported("a tuple struct")
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, Unsupported> {
        unsupported("an enum")
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, Unsupported> {
        unsupported("a map")
    }
    fn serialize_struct(self, name: &'static str, _: usize) -> Result<NamedStruct, Unsupported> {
        Ok(NamedStruct(name))
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, Unsupported> {
        unsupported("an enum")
    }
}

/// A nested struct: its fields are not looked at, its name is the kind.
struct NamedStruct(&'static str);

impl ser::SerializeStruct for NamedStruct {
    type Ok = String;
    type Error = Unsupported;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        _: &'static str,
        _: &T,
    ) -> Result<(), Unsupported> {
        Ok(())
    }
    fn end(self) -> Result<String, Unsupported> {
        Ok(self.0.to_string())
    }
}

/// An unbounded sequence (`T[]`): the kind of its first element, `?` when it has none.
struct SequenceKind(Option<String>);

impl ser::SerializeSeq for SequenceKind {
    type Ok = String;
    type Error = Unsupported;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), Unsupported> {
        if self.0.is_none() {
            self.0 = Some(value.serialize(KindOf)?);
        }
        Ok(())
    }
    fn end(self) -> Result<String, Unsupported> {
        Ok(format!("{}[]", self.0.as_deref().unwrap_or("?")))
    }
}
