//! Unit tests of the OpenEXR reader's attribute and selection rules (files
//! are read in tests/exr_real.rs).

use super::*;
