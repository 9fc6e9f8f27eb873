//! Exactness on every mesh of the shared data set (skipped with a message when absent).
