//! File formats: `.pomdp` models and `.policy` / JSON policies. Each has a reader and a writer whose output
//! reads back to the same value.

pub(crate) mod lexer;
pub mod policy_file;
pub mod pomdp_file;

pub use policy_file::{policy_from_json, policy_to_json, read_policy_xml, write_policy_xml};
pub use pomdp_file::{
    Loaded, ParseOptions, REFERENCE_ROW_SUM_TOLERANCE, load_pomdp_path, load_pomdp_str, read_pomdp_path,
    read_pomdp_str, write_pomdp,
};
