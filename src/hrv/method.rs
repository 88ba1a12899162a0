//! (being written)

/// How the metrics are computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Method {}
