//! Where definitions come from: the bundled set, `--msg-path` folders, and the texts the
//! recordings carry. A [`Registry`] answers "the definition of type T in dialect D".

use super::msg_text::parse_msg;
use super::types::{Dialect, MsgDef, TypeName};
use super::DefinitionError;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

mod bundled {
    include!(concat!(env!("OUT_DIR"), "/bundled_msgs.rs"));
}

/// A set of message definitions keyed by dialect and type name.
#[derive(Clone, Debug, Default)]
pub struct Registry {
    defs: HashMap<(Dialect, TypeName), Arc<MsgDef>>,
}

/// A problem with a `--msg-path` folder.
#[derive(Debug, thiserror::Error)]
pub enum MsgPathError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: {source}")]
    Definition {
        path: String,
        source: DefinitionError,
    },
}

impl Registry {
    /// An empty registry.
    pub fn empty() -> Registry {
        Registry::default()
    }

    /// The bundled definitions (msgs/README.md).
    pub fn bundled() -> Registry {
        let mut reg = Registry::default();
        for (rel, text) in bundled::BUNDLED {
            // rel = "ros2/sensor_msgs/msg/Image.msg"
            let mut parts = rel.split('/');
            let (Some(gen), Some(pkg), Some(_kind), Some(file)) =
                (parts.next(), parts.next(), parts.next(), parts.next())
            else {
                continue;
            };
            let dialect = if gen == "ros1" {
                Dialect::Ros1
            } else {
                Dialect::Ros2
            };
            let name = TypeName::new(pkg, file.trim_end_matches(".msg"));
            // The bundled files are tested to parse (tests::bundled_set_parses).
            if let Ok(def) = parse_msg(&name, text, dialect, 1) {
                reg.insert(dialect, def);
            }
        }
        reg
    }

    /// Adds (or replaces) one definition.
    pub fn insert(&mut self, dialect: Dialect, def: MsgDef) {
        self.defs.insert((dialect, def.name.clone()), Arc::new(def));
    }

    /// The definition of `name`, if known.
    pub fn get(&self, dialect: Dialect, name: &TypeName) -> Option<&Arc<MsgDef>> {
        self.defs.get(&(dialect, name.clone()))
    }

    /// How many definitions it holds.
    pub fn len(&self) -> usize {
        self.defs.len()
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.defs.is_empty()
    }

    /// Loads every `.msg` under `dir`, laid out as `<pkg>/msg/<Name>.msg` or `<pkg>/<Name>.msg`,
    /// into both dialects.
    pub fn add_msg_path(&mut self, dir: &Path) -> Result<usize, MsgPathError> {
        let mut count = 0;
        let mut stack = vec![dir.to_path_buf()];
        while let Some(d) = stack.pop() {
            let entries = std::fs::read_dir(&d).map_err(|source| MsgPathError::Io {
                path: d.display().to_string(),
                source,
            })?;
            let mut paths: Vec<_> = entries.filter_map(Result::ok).map(|e| e.path()).collect();
            paths.sort();
            for path in paths {
                if path.is_dir() {
                    stack.push(path);
                    continue;
                }
                if path.extension().is_none_or(|e| e != "msg") {
                    continue;
                }
                let short = path
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .unwrap_or_default();
                let parent = path.parent();
                let pkg_dir = match parent.and_then(|p| p.file_name()).and_then(|s| s.to_str()) {
                    Some("msg") => parent.and_then(|p| p.parent()),
                    _ => parent,
                };
                let pkg = pkg_dir
                    .and_then(|p| p.file_name())
                    .and_then(|s| s.to_str())
                    .unwrap_or_default();
                let text = std::fs::read_to_string(&path).map_err(|source| MsgPathError::Io {
                    path: path.display().to_string(),
                    source,
                })?;
                let name = TypeName::new(pkg, short);
                for dialect in [Dialect::Ros1, Dialect::Ros2] {
                    let def = parse_msg(&name, &text, dialect, 1).map_err(|source| {
                        MsgPathError::Definition {
                            path: path.display().to_string(),
                            source,
                        }
                    })?;
                    self.insert(dialect, def);
                }
                count += 1;
            }
        }
        Ok(count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_set_parses() {
        for (rel, text) in bundled::BUNDLED {
            let dialect = if rel.starts_with("ros1") {
                Dialect::Ros1
            } else {
                Dialect::Ros2
            };
            let name = TypeName::new("p", "T");
            if let Err(e) = parse_msg(&name, text, dialect, 1) {
                panic!("{rel}: {e}");
            }
        }
        let reg = Registry::bundled();
        assert_eq!(reg.len(), bundled::BUNDLED.len());
        let image = TypeName::parse("sensor_msgs/Image").expect("name");
        assert!(reg.get(Dialect::Ros1, &image).is_some());
        assert!(reg.get(Dialect::Ros2, &image).is_some());
        let custom = TypeName::parse("livox_ros_driver2/msg/CustomMsg").expect("name");
        assert_eq!(
            reg.get(Dialect::Ros2, &custom).map(|d| d.fields.len()),
            Some(6)
        );
    }
}
