//! Prints what reading a mesh finds: `cargo run -p sdfray-grid --example mesh_info -- MESH`.
fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: mesh_info MESH");
        std::process::exit(2);
    };
    match sdfray_grid::Mesh::load(&path) {
        Ok((mesh, report)) => {
            let b = mesh.bounds();
            println!("{path}: {report}\nbox {} .. {}", b.min, b.max);
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
