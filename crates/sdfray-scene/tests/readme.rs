//! The scene file shown in the README loads.

#[test]
fn the_readme_scene_example_loads() {
    let readme = include_str!("../../../README.md");
    let start = readme.find("```toml\n").expect("a toml block") + 8;
    let end = start + readme[start..].find("```").expect("closed");
    let scene = sdfray_scene::load_str(
        &readme[start..end],
        sdfray_scene::Format::Toml,
        std::path::Path::new("."),
    )
    .unwrap_or_else(|e| panic!("README scene: {e}"));
    assert_eq!(scene.render.method, "segment");
    assert_eq!(scene.render.width, 640);
    assert!(scene.shape.node_count() >= 5);
}
