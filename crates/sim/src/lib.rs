//! # nadir-sim — scenario runner (being written)
