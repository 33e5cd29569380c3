//! Parser for the OMG IDL subset that rosidl generates (`ros2idl` MCAP schemas): nested
//! modules, structs, typedefs of arrays, `sequence<T[, N]>`, bounded strings, constants
//! modules and annotations (skipped).

use super::types::{Arity, BaseType, ConstantDef, Dialect, FieldDef, MsgDef, TypeName};
use super::DefinitionError;
use std::collections::HashMap;

#[derive(Clone, Debug, PartialEq)]
enum Token {
    Ident(String),
    Number(String),
    Str(String),
    Punct(char),
    Scope,
}

struct Lexed {
    tokens: Vec<(Token, usize)>,
}

fn lex(text: &str, owner: &str) -> Result<Lexed, DefinitionError> {
    let bytes = text.as_bytes();
    let mut i = 0;
    let mut line = 1;
    let mut tokens = Vec::new();
    let err = |line: usize, what: String| DefinitionError {
        type_name: owner.into(),
        line,
        what,
    };
    while i < bytes.len() {
        let c = bytes[i];
        match c {
            b'\n' => {
                line += 1;
                i += 1;
            }
            c if c.is_ascii_whitespace() => i += 1,
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i + 1 < bytes.len() && !(bytes[i] == b'*' && bytes[i + 1] == b'/') {
                    if bytes[i] == b'\n' {
                        line += 1;
                    }
                    i += 1;
                }
                i += 2;
            }
            b'#' => {
                // Preprocessor lines (#include): the definitions they name come as sections.
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'"' => {
                let start_line = line;
                let mut s = String::new();
                i += 1;
                loop {
                    match bytes.get(i) {
                        None => return Err(err(start_line, "a closing quote".into())),
                        Some(b'"') => {
                            i += 1;
                            break;
                        }
                        Some(b'\\') => {
                            if let Some(&n) = bytes.get(i + 1) {
                                s.push(match n {
                                    b'n' => '\n',
                                    b't' => '\t',
                                    other => other as char,
                                });
                            }
                            i += 2;
                        }
                        Some(&b) => {
                            if b == b'\n' {
                                line += 1;
                            }
                            s.push(b as char);
                            i += 1;
                        }
                    }
                }
                tokens.push((Token::Str(s), start_line));
            }
            b':' if bytes.get(i + 1) == Some(&b':') => {
                tokens.push((Token::Scope, line));
                i += 2;
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                let start = i;
                while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                    i += 1;
                }
                tokens.push((Token::Ident(text[start..i].to_string()), line));
            }
            c if c.is_ascii_digit() || c == b'-' || c == b'.' => {
                let start = i;
                i += 1;
                while i < bytes.len()
                    && (bytes[i].is_ascii_alphanumeric() || matches!(bytes[i], b'.' | b'+' | b'-'))
                {
                    i += 1;
                }
                tokens.push((Token::Number(text[start..i].to_string()), line));
            }
            b'{' | b'}' | b';' | b'<' | b'>' | b',' | b'(' | b')' | b'[' | b']' | b'=' | b'@'
            | b':' => {
                tokens.push((Token::Punct(c as char), line));
                i += 1;
            }
            other => return Err(err(line, format!("IDL text, found byte {other:#04x}"))),
        }
    }
    Ok(Lexed { tokens })
}

struct Parser<'t> {
    tokens: &'t [(Token, usize)],
    pos: usize,
    owner: String,
    typedefs: HashMap<String, (BaseType, Arity)>,
    defs: Vec<MsgDef>,
    constants: HashMap<String, Vec<ConstantDef>>,
}

impl<'t> Parser<'t> {
    /// The line of the token last consumed (the one an error is about).
    fn line(&self) -> usize {
        self.tokens
            .get(self.pos.saturating_sub(1))
            .or_else(|| self.tokens.last())
            .map(|t| t.1)
            .unwrap_or(1)
    }

    fn err(&self, what: impl Into<String>) -> DefinitionError {
        DefinitionError {
            type_name: self.owner.clone(),
            line: self.line(),
            what: what.into(),
        }
    }

    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.pos).map(|t| &t.0)
    }

    fn next(&mut self) -> Option<Token> {
        let t = self.tokens.get(self.pos).map(|t| t.0.clone());
        self.pos += 1;
        t
    }

    fn expect_punct(&mut self, c: char) -> Result<(), DefinitionError> {
        match self.next() {
            Some(Token::Punct(p)) if p == c => Ok(()),
            other => Err(self.err(format!("`{c}`, found {other:?}"))),
        }
    }

    fn ident(&mut self) -> Result<String, DefinitionError> {
        match self.next() {
            Some(Token::Ident(s)) => Ok(s),
            other => Err(self.err(format!("a name, found {other:?}"))),
        }
    }

    fn skip_annotation(&mut self) -> Result<(), DefinitionError> {
        // `@name` or `@name (...)`, parentheses balanced.
        self.ident()?;
        if self.peek() == Some(&Token::Punct('(')) {
            let mut depth = 0usize;
            loop {
                match self.next() {
                    Some(Token::Punct('(')) => depth += 1,
                    Some(Token::Punct(')')) => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    None => return Err(self.err("a closing `)` of an annotation")),
                    _ => {}
                }
            }
        }
        Ok(())
    }

    fn definitions(&mut self, scope: &mut Vec<String>) -> Result<(), DefinitionError> {
        while let Some(tok) = self.peek().cloned() {
            match tok {
                Token::Punct('}') => return Ok(()),
                Token::Punct('@') => {
                    self.pos += 1;
                    self.skip_annotation()?;
                }
                Token::Ident(word) => match word.as_str() {
                    "module" => {
                        self.pos += 1;
                        let name = self.ident()?;
                        self.expect_punct('{')?;
                        scope.push(name);
                        self.definitions(scope)?;
                        scope.pop();
                        self.expect_punct('}')?;
                        self.expect_punct(';')?;
                    }
                    "struct" => {
                        self.pos += 1;
                        self.structure(scope)?;
                    }
                    "typedef" => {
                        self.pos += 1;
                        let (base, arity) = self.type_spec(scope)?;
                        let name = self.ident()?;
                        let arity = self.array_suffix(arity)?;
                        self.expect_punct(';')?;
                        self.typedefs.insert(name, (base, arity));
                    }
                    "const" => {
                        self.pos += 1;
                        let (base, _) = self.type_spec(scope)?;
                        let name = self.ident()?;
                        self.expect_punct('=')?;
                        let value = match self.next() {
                            Some(Token::Number(n)) => n,
                            Some(Token::Str(s)) => s,
                            Some(Token::Ident(s)) => s,
                            other => {
                                return Err(self.err(format!("a constant value, found {other:?}")))
                            }
                        };
                        self.expect_punct(';')?;
                        // Constants live in module `<Name>_Constants` beside struct `<Name>`.
                        let owner = scope
                            .last()
                            .and_then(|m| m.strip_suffix("_Constants"))
                            .unwrap_or_default()
                            .to_string();
                        self.constants.entry(owner).or_default().push(ConstantDef {
                            name,
                            base,
                            value,
                        });
                    }
                    other => {
                        return Err(
                            self.err(format!("module, struct, typedef or const, found `{other}`"))
                        )
                    }
                },
                Token::Punct(';') => self.pos += 1,
                other => return Err(self.err(format!("a definition, found {other:?}"))),
            }
        }
        Ok(())
    }

    fn structure(&mut self, scope: &[String]) -> Result<(), DefinitionError> {
        let name = self.ident()?;
        self.expect_punct('{')?;
        let type_name = match scope {
            [pkg, kind, ..] => TypeName::parse(&format!("{pkg}/{kind}/{name}")),
            [pkg] => Some(TypeName::new(pkg, &name)),
            [] => None,
        }
        .ok_or_else(|| self.err(format!("struct `{name}` inside a package module")))?;
        let mut fields = Vec::new();
        loop {
            match self.peek().cloned() {
                Some(Token::Punct('}')) => {
                    self.pos += 1;
                    break;
                }
                Some(Token::Punct('@')) => {
                    self.pos += 1;
                    self.skip_annotation()?;
                }
                Some(_) => {
                    let (base, arity) = self.type_spec(scope)?;
                    let fname = self.ident()?;
                    let arity = self.array_suffix(arity)?;
                    self.expect_punct(';')?;
                    fields.push(FieldDef {
                        name: fname,
                        base,
                        arity,
                        default: None,
                    });
                }
                None => return Err(self.err(format!("the end of struct `{name}`"))),
            }
        }
        self.expect_punct(';')?;
        self.defs.push(MsgDef {
            name: type_name,
            fields,
            constants: Vec::new(),
        });
        Ok(())
    }

    fn array_suffix(&mut self, arity: Arity) -> Result<Arity, DefinitionError> {
        if self.peek() != Some(&Token::Punct('[')) {
            return Ok(arity);
        }
        self.pos += 1;
        let n = match self.next() {
            Some(Token::Number(n)) => n.parse::<u32>().map_err(|_| self.err("an array size"))?,
            other => return Err(self.err(format!("an array size, found {other:?}"))),
        };
        self.expect_punct(']')?;
        if arity != Arity::Single {
            return Err(self.err("one array dimension"));
        }
        Ok(Arity::Fixed(n))
    }

    fn type_spec(&mut self, scope: &[String]) -> Result<(BaseType, Arity), DefinitionError> {
        let first = self.ident()?;
        let prim = match first.as_str() {
            "sequence" => {
                self.expect_punct('<')?;
                let (base, inner) = self.type_spec(scope)?;
                if inner != Arity::Single {
                    return Err(self.err("a sequence of a non-array type"));
                }
                let arity = if self.peek() == Some(&Token::Punct(',')) {
                    self.pos += 1;
                    match self.next() {
                        Some(Token::Number(n)) => {
                            Arity::Bounded(n.parse().map_err(|_| self.err("a sequence bound"))?)
                        }
                        other => return Err(self.err(format!("a sequence bound, found {other:?}"))),
                    }
                } else {
                    Arity::Dynamic
                };
                self.expect_punct('>')?;
                return Ok((base, arity));
            }
            "string" | "wstring" => {
                let bound = if self.peek() == Some(&Token::Punct('<')) {
                    self.pos += 1;
                    let n = match self.next() {
                        Some(Token::Number(n)) => {
                            n.parse::<u32>().map_err(|_| self.err("a string bound"))?
                        }
                        other => return Err(self.err(format!("a string bound, found {other:?}"))),
                    };
                    self.expect_punct('>')?;
                    Some(n)
                } else {
                    None
                };
                return Ok((
                    if first == "string" {
                        BaseType::String(bound)
                    } else {
                        BaseType::WString(bound)
                    },
                    Arity::Single,
                ));
            }
            "boolean" => Some(BaseType::Bool),
            "octet" => Some(BaseType::Byte),
            "char" => Some(BaseType::Char),
            "wchar" => Some(BaseType::UInt16),
            "float" => Some(BaseType::Float32),
            "double" => Some(BaseType::Float64),
            "short" => Some(BaseType::Int16),
            "long" => {
                if self.peek() == Some(&Token::Ident("long".into())) {
                    self.pos += 1;
                    Some(BaseType::Int64)
                } else if self.peek() == Some(&Token::Ident("double".into())) {
                    return Err(self.err("a supported type (long double is not)"));
                } else {
                    Some(BaseType::Int32)
                }
            }
            "unsigned" => {
                let w = self.ident()?;
                Some(match w.as_str() {
                    "short" => BaseType::UInt16,
                    "long" => {
                        if self.peek() == Some(&Token::Ident("long".into())) {
                            self.pos += 1;
                            BaseType::UInt64
                        } else {
                            BaseType::UInt32
                        }
                    }
                    other => {
                        return Err(
                            self.err(format!("short or long after unsigned, found `{other}`"))
                        )
                    }
                })
            }
            other => BaseType::primitive(other, Dialect::Ros2)
                .filter(|b| !matches!(b, BaseType::String(_) | BaseType::WString(_))),
        };
        if let Some(p) = prim {
            return Ok((p, Arity::Single));
        }
        // A scoped name `pkg::msg::Name`, or a typedef / struct of this scope.
        let mut parts = vec![first];
        while self.peek() == Some(&Token::Scope) {
            self.pos += 1;
            parts.push(self.ident()?);
        }
        if parts.len() == 1 {
            if let Some(td) = self.typedefs.get(&parts[0]) {
                return Ok(td.clone());
            }
            let mut full: Vec<String> = scope.iter().take(2).cloned().collect();
            full.push(parts[0].clone());
            parts = full;
        }
        let name = TypeName::parse(&parts.join("/"))
            .ok_or_else(|| self.err(format!("a type name, found `{}`", parts.join("::"))))?;
        Ok((BaseType::Complex(name), Arity::Single))
    }
}

/// Parses an IDL text; sections are separated by a line of `=` and `IDL: pkg/msg/Name`, which
/// only serves as a boundary here since the modules name every struct.
pub fn parse_idl_sections(main: &TypeName, text: &str) -> Result<Vec<MsgDef>, DefinitionError> {
    let mut all = Vec::new();
    let mut section = String::new();
    let mut offset_line = 0usize;
    let mut section_start = 0usize;
    let flush =
        |section: &str, start: usize, all: &mut Vec<MsgDef>| -> Result<(), DefinitionError> {
            let lexed = lex(section, main.as_str()).map_err(|mut e| {
                e.line += start;
                e
            })?;
            let mut parser = Parser {
                tokens: &lexed.tokens,
                pos: 0,
                owner: main.to_string(),
                typedefs: HashMap::new(),
                defs: Vec::new(),
                constants: HashMap::new(),
            };
            parser
                .definitions(&mut Vec::new())
                .and_then(|()| match parser.peek() {
                    None => Ok(()),
                    Some(t) => Err(parser.err(format!("the end of the text, found {t:?}"))),
                })
                .map_err(|mut e| {
                    e.line += start;
                    e
                })?;
            let mut constants = parser.constants;
            for mut def in parser.defs {
                if let Some(c) = constants.remove(def.name.short()) {
                    def.constants = c;
                }
                all.push(def);
            }
            Ok(())
        };
    for line in text.lines() {
        offset_line += 1;
        let t = line.trim();
        if t.len() >= 3 && t.chars().all(|c| c == '=') {
            flush(&section, section_start, &mut all)?;
            section.clear();
            section_start = offset_line;
            continue;
        }
        if t.starts_with("IDL:") {
            section.push('\n');
            continue;
        }
        section.push_str(line);
        section.push('\n');
    }
    flush(&section, section_start, &mut all)?;
    // The main type first, as the .msg parser returns it.
    if let Some(pos) = all.iter().position(|d| &d.name == main) {
        let main_def = all.remove(pos);
        all.insert(0, main_def);
    } else {
        return Err(DefinitionError {
            type_name: main.to_string(),
            line: 1,
            what: format!("a struct named `{}` in the IDL", main.short()),
        });
    }
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rosidl_style_idl() {
        let text = r#"// generated from rosidl_adapter/resource/msg.idl.em
#include "builtin_interfaces/msg/Time.idl"

module std_msgs {
  module msg {
    @verbatim (language="comment", text=
      "Standard metadata" "\n"
      "for stamped data.")
    struct Header {
      builtin_interfaces::msg::Time stamp;
      string frame_id;
    };
  };
};
================================================================================
IDL: builtin_interfaces/msg/Time
module builtin_interfaces {
  module msg {
    struct Time {
      @default (value=0)
      int32 sec;
      uint32 nanosec;
    };
  };
};
================================================================================
IDL: sensor_msgs/msg/X
module sensor_msgs {
  module msg {
    typedef double double__9[9];
    module X_Constants {
      const uint8 A = 7;
      const string S = "s";
    };
    struct X {
      double__9 k;
      sequence<uint8> data;
      sequence<int32, 4> small;
      string<8> name;
      unsigned long long big;
      float f[3];
    };
  };
};
"#;
        let main = TypeName::parse("std_msgs/msg/Header").expect("name");
        let defs = parse_idl_sections(&main, text).expect("parses");
        assert_eq!(defs[0].name, main);
        assert_eq!(
            defs[0].fields[0].base,
            BaseType::Complex(TypeName::parse("builtin_interfaces/msg/Time").expect("n"))
        );
        let x = defs.iter().find(|d| d.name.short() == "X").expect("X");
        assert_eq!(x.fields[0].base, BaseType::Float64);
        assert_eq!(x.fields[0].arity, Arity::Fixed(9));
        assert_eq!(x.fields[1].arity, Arity::Dynamic);
        assert_eq!(x.fields[2].arity, Arity::Bounded(4));
        assert_eq!(x.fields[3].base, BaseType::String(Some(8)));
        assert_eq!(x.fields[4].base, BaseType::UInt64);
        assert_eq!(x.fields[5].arity, Arity::Fixed(3));
        assert_eq!(x.constants.len(), 2);
        assert_eq!(x.constants[0].value, "7");
    }

    #[test]
    fn idl_errors_have_lines() {
        let main = TypeName::parse("p/msg/T").expect("name");
        let err = parse_idl_sections(
            &main,
            "module p {\n module msg {\n struct T {\n int32 ;\n };\n };\n};\n",
        )
        .expect_err("missing name");
        assert_eq!(err.line, 4);
    }
}
