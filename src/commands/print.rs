//! Printing shared by the subcommands.

/// The object table: id, particles, mass share, position.
pub fn objects<'a>(
    rows: impl IntoIterator<Item = (u32, u32, f64, &'a [f64; 3])>,
) -> anyhow::Result<()> {
    let mut rows = rows.into_iter().peekable();
    if rows.peek().is_none() {
        return Ok(());
    }
    out!(
        "  {:>5} {:>9} {:>10}   position",
        "id",
        "particles",
        "mass share"
    );
    for (id, particles, share, p) in rows {
        out!(
            "  {id:>5} {particles:>9} {share:>10.4}   ({:+.3}, {:+.3}, {:+.3})",
            p[0],
            p[1],
            p[2]
        );
    }
    Ok(())
}
