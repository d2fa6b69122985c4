//! intel_tex_2 links prebuilt ISPC objects that call into the C++ runtime, which its own build
//! script does not link.
fn main() {
    println!("cargo:rustc-link-lib=stdc++");
}
