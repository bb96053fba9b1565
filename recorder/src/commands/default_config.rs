//! `recorder default-config`.

pub fn run() -> anyhow::Result<()> {
    print!("{}", recorder::Config::default().to_toml_string());
    Ok(())
}
