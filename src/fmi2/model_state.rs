//! The FMI 2.0 Co-Simulation states an instance moves through, and which states allow each
//! call (the masks `api.rs` dispatches with).

/// The FMI 2.0 CS states (FMI 2.0.x figure 6), without the asynchronous ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum ModelState {
    Instantiated = 0,
    InitializationMode = 1,
    StepComplete = 2,
    Terminated = 3,
    Error = 4,
    Fatal = 5,
}

impl ModelState {
    pub fn from_u8(v: u8) -> Option<ModelState> {
        [
            ModelState::Instantiated,
            ModelState::InitializationMode,
            ModelState::StepComplete,
            ModelState::Terminated,
            ModelState::Error,
        ]
        .into_iter()
        .find(|m| *m as u8 == v)
    }
    fn bit(self) -> u8 {
        1 << self as u8
    }

    /// A call whose `mask` does not hold this state is refused.
    pub fn check(self, function: &str, mask: Mask) -> Result<(), String> {
        if mask & self.bit() != 0 {
            Ok(())
        } else {
            Err(format!("{function} is not allowed in state {self:?}"))
        }
    }
}

/// Which states allow a call, as a bit set over [`ModelState`] (after Reference-FMUs).
pub type Mask = u8;
const INSTANTIATED: Mask = 1 << ModelState::Instantiated as u8;
const INIT: Mask = 1 << ModelState::InitializationMode as u8;
const STEP: Mask = 1 << ModelState::StepComplete as u8;
const TERMINATED: Mask = 1 << ModelState::Terminated as u8;
const ERROR: Mask = 1 << ModelState::Error as u8;
pub const ANY: Mask =
    INSTANTIATED | INIT | STEP | TERMINATED | ERROR | (1 << ModelState::Fatal as u8);
pub const NOT_FATAL: Mask = INSTANTIATED | INIT | STEP | TERMINATED | ERROR;
pub const M_SETUP_EXPERIMENT: Mask = INSTANTIATED;
pub const M_ENTER_INIT: Mask = INSTANTIATED;
pub const M_EXIT_INIT: Mask = INIT;
pub const M_DO_STEP: Mask = STEP;
pub const M_TERMINATE: Mask = STEP;
pub const M_GET: Mask = INIT | STEP | TERMINATED | ERROR;
pub const M_SET: Mask = INSTANTIATED | INIT | STEP;
pub const M_STATUS: Mask = STEP | TERMINATED | ERROR;
