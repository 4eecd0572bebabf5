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

/// The README's settings table names every setting as a scene key, and no
/// key that is not one: its "scene `[render]`" column is the list of
/// settings.
#[test]
fn the_readme_settings_table_lists_every_setting() {
    let readme = include_str!("../../../README.md");
    let start = readme.find("## Settings").expect("a settings section");
    let table = &readme[start..];
    let header = table
        .lines()
        .find(|l| l.starts_with("| setting |"))
        .expect("the table's header");
    let column = header
        .split('|')
        .position(|c| c.contains("scene `[render]`"))
        .expect("the scene column");
    let mut keys = Vec::new();
    for line in table
        .lines()
        .skip_while(|l| !l.starts_with("| setting |"))
        .skip(2)
    {
        if !line.starts_with('|') {
            break;
        }
        let cell = line.split('|').nth(column).unwrap_or_default();
        // Keys are the backquoted words of the cell (`[[lights]]` is no setting).
        for part in cell.split('`').skip(1).step_by(2) {
            if part
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
            {
                keys.push(part.to_string());
            }
        }
    }
    let mut names: Vec<String> = sdfray_scene::SETTINGS
        .iter()
        .map(|s| s.name.to_string())
        .collect();
    keys.sort();
    names.sort();
    assert_eq!(keys, names);
}
