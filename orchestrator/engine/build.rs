//! Compiles the C-variadic FMI logger callback (see csrc/logger.c).
fn main() {
    println!("cargo:rerun-if-changed=csrc/logger.c");
    cc::Build::new()
        .file("csrc/logger.c")
        .warnings(true)
        .compile("drape_fmi_logger");
}
