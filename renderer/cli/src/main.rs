//! The `footprint` program: the command line of `lib.rs`.

fn main() {
    std::process::exit(footprint::main(std::env::args_os()));
}
