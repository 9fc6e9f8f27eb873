//! Table 1 metrics (work in progress).
