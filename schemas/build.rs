//! Compiles `proto/activenem.proto` with protox (pure Rust, no `protoc`), emits
//! the Rust types with prost-build, and keeps the encoded descriptor set so the
//! MCAP writer can embed it as the channel schema (self-describing files).
fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=proto/activenem.proto");
    let fds = protox::compile(["proto/activenem.proto"], ["proto"])?;
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR")?);
    std::fs::write(
        out.join("activenem_descriptor.bin"),
        prost::Message::encode_to_vec(&fds),
    )?;
    prost_build::Config::new().compile_fds(fds)?;
    Ok(())
}
