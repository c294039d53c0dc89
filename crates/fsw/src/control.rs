//! Controller and modes (being written).

/// Controller and mode parameters (SI).
#[derive(Clone, Copy, Debug)]
pub struct ControlParams {
    /// Time after which the filter goes in the loop, s (paper: 30 000 s).
    pub filter_in_loop_after_s: f64,
}
