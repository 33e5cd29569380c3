//! The messages of some roles in record-time order, each with its ordinal: its position in its
//! role's stream. Stamps (sync) and every later pass (conversion, pairs) number messages
//! through this one iterator, so an ordinal names the same message everywhere.

use crate::run::{Run, RunError};
use irispath_ingest::recording::Messages;
use irispath_ingest::role::SensorRole;
use irispath_ingest::Message;
use std::collections::HashMap;

/// Iterator over (role, ordinal, message).
pub struct RoleMessages<'r> {
    inner: Messages<'r>,
    by_conn: HashMap<usize, SensorRole>,
    ordinals: HashMap<SensorRole, usize>,
}

/// The messages of `roles` (each role's topic, all its connections).
pub fn role_messages<'r>(run: &'r Run, roles: &[SensorRole]) -> Result<RoleMessages<'r>, RunError> {
    let mut by_conn = HashMap::new();
    for &role in roles {
        for &c in &run.role(role)?.connections {
            by_conn.insert(c, role);
        }
    }
    let mut conns: Vec<usize> = by_conn.keys().copied().collect();
    conns.sort_unstable();
    Ok(RoleMessages {
        inner: run.recording.messages(Some(&conns)),
        by_conn,
        ordinals: HashMap::new(),
    })
}

impl<'r> Iterator for RoleMessages<'r> {
    type Item = Result<(SensorRole, usize, Message<'r>), RunError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let m = match self.inner.next()? {
                Ok(m) => m,
                Err(e) => return Some(Err(e.into())),
            };
            let Some(&role) = self.by_conn.get(&m.conn_index) else {
                continue;
            };
            let ord = self.ordinals.entry(role).or_insert(0);
            let ordinal = *ord;
            *ord += 1;
            return Some(Ok((role, ordinal, m)));
        }
    }
}
