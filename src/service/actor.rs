//! Who asks: the token holder, its role and the request it came in.

use crate::access::Role;
use crate::audit::record::Author;
use crate::service::error::ServiceError;
use uuid::Uuid;

/// The caller of a use case.
#[derive(Debug, Clone, PartialEq)]
pub struct Actor {
    /// The id of the token used.
    pub token_id: Uuid,
    pub role: Role,
    /// The request id (`x-request-id`), recorded with what it writes.
    pub request_id: Option<String>,
}

impl Actor {
    /// Admit the actor only if its role is one of `roles`
    /// (`operations.md` §7).
    pub fn require(&self, roles: &[Role]) -> Result<(), ServiceError> {
        if roles.contains(&self.role) {
            Ok(())
        } else {
            Err(ServiceError::Forbidden {
                role: self.role,
                allowed: roles.to_vec(),
            })
        }
    }

    /// The actor as a decision record names it.
    pub fn author(&self) -> Author {
        Author::Token {
            token_id: self.token_id,
            role: self.role,
        }
    }
}
