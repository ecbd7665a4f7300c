//! Benchmarks printed as a table by `filament bench`.
pub fn table(_quick: bool) -> Result<String, String> {
    Err("bench: not built yet".into())
}
