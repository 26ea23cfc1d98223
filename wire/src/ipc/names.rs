//! The domain and its service names: every service of a domain `D` is named
//! `quad/D/<service>`, `<service>` from its entry of [`super::settings`].

use super::error::IpcError;
use super::settings;

/// The domain used when `--domain` is not given.
pub const DEFAULT_DOMAIN: &str = "quad";

/// Checks a domain name: 1-64 characters of `A-Z a-z 0-9 _ -`.
///
/// ```
/// assert!(quad_wire::ipc::check_domain("quad").is_ok());
/// assert!(quad_wire::ipc::check_domain("a/b").is_err());
/// ```
pub fn check_domain(domain: &str) -> Result<String, IpcError> {
    if !domain.is_empty()
        && domain.len() <= 64
        && domain
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        Ok(domain.to_string())
    } else {
        Err(IpcError::InvalidDomain {
            domain: domain.to_string(),
        })
    }
}

/// The service names of one domain.
#[derive(Clone, Debug)]
pub struct ServiceNames {
    pub domain: String,
}

impl ServiceNames {
    pub fn new(domain: &str) -> Self {
        Self {
            domain: domain.to_string(),
        }
    }
    fn name(&self, s: &str) -> String {
        format!("quad/{}/{s}", self.domain)
    }
    /// Plant -> controller: [`StateV1`](super::StateV1), every tick.
    pub fn state(&self) -> String {
        self.name(settings::STATE.name)
    }
    /// Plant -> controller: [`ReferenceV1`](super::ReferenceV1), when it changes.
    pub fn reference(&self) -> String {
        self.name(settings::REFERENCE.name)
    }
    /// Controller -> plant: [`CommandV1`](super::CommandV1), every tick.
    pub fn command(&self) -> String {
        self.name(settings::COMMAND.name)
    }
    /// Fault injector -> plant: [`EventV1`](super::EventV1) (faults, reference changes,
    /// schedules).
    pub fn events(&self) -> String {
        self.name(settings::EVENTS.name)
    }
    /// `controller select` -> controller: request-response.
    pub fn select(&self) -> String {
        self.name(settings::SELECT.name)
    }
    /// Held by the controller of priority `p` (one publisher at most): two controllers with one
    /// priority cannot run on a domain.
    pub fn controller_priority(&self, p: u8) -> String {
        self.name(&settings::PRIORITY.name.replace("<P>", &p.to_string()))
    }
    /// Event: a new state was published.
    pub fn state_ready(&self) -> String {
        self.name(settings::STATE_READY.name)
    }
    /// Event: a new command was published.
    pub fn command_ready(&self) -> String {
        self.name(settings::COMMAND_READY.name)
    }
    /// Event service whose single notifier the running schedule sender (`fault-injector
    /// <preset|scenario>`) holds: a second sender on the domain is refused. Not in [`Self::all`]
    /// (it exists only while a schedule sender runs).
    pub fn schedule_sender(&self) -> String {
        self.name(settings::SCHEDULE_SENDER.name)
    }
    /// Every name, for documentation and tests.
    pub fn all(&self) -> [String; 7] {
        [
            self.state(),
            self.reference(),
            self.command(),
            self.events(),
            self.select(),
            self.state_ready(),
            self.command_ready(),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn domains_are_checked_and_named_into_every_service() {
        assert!(check_domain("").is_err());
        assert!(check_domain("has space").is_err());
        assert!(check_domain(&"a".repeat(65)).is_err());
        assert_eq!(check_domain("lab-2_B").unwrap(), "lab-2_B");
        let e = check_domain("a/b").unwrap_err();
        assert!(matches!(&e, IpcError::InvalidDomain { domain } if domain == "a/b"));
        assert_eq!(
            e.to_string(),
            "domain must be 1-64 characters of A-Z a-z 0-9 _ -, got 'a/b'"
        );
        let n = ServiceNames::new("lab-2");
        assert!(n.all().iter().all(|s| s.starts_with("quad/lab-2/")));
        assert_eq!(n.schedule_sender(), "quad/lab-2/fault-injector/schedule");
        assert!(!n.all().contains(&n.schedule_sender()));
    }
}
