//! The integration test the README's "Use it in your tests" shows, verbatim
//! (`the_readme_shows_this_file` below holds the two together).

use larson::{InitialConditions, RecordOptions, Recording, RunOptions, Scene, Simulation};

#[test]
fn fig2_holds_its_objects_at_3_tff_in_both_formats() -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let (scene, seed) = Scene::find("fig2")?;
    let mut params = scene.params(seed);
    params.t_end_tff = 3.0;
    for file in ["fig2.rrd", "fig2.mcap"] {
        let path = dir.path().join(file);
        let mut sim = Simulation::new(params.clone(), InitialConditions::Sphere)?;
        let mut recorder = larson::create_recorder(&path, "fig2", RecordOptions::default())?;
        let summary = larson::run(&mut sim, &mut recorder, RunOptions::default())?;

        let rec = Recording::open(&path)?;
        let at_end = rec.inspect(3.0)?;
        assert_eq!(at_end.object_count, summary.object_count, "{file}");
        // The first object formed: its step holds one more object than the step before.
        let formed = rec
            .events
            .iter()
            .find(|e| matches!(e, larson::Event::Formed(_)))
            .expect("an object formed");
        let before = rec.inspect_step(formed.step() - 1)?.object_count;
        assert_eq!(
            rec.inspect_step(formed.step())?.object_count,
            before + 1,
            "{file}"
        );
    }
    Ok(())
}
// (end of the README's example)

#[test]
fn the_readme_shows_this_file() {
    let readme = include_str!("../README.md");
    let this = include_str!("readme_example.rs");
    let start = this.find("use larson::").unwrap();
    let end = this.find("// (end of the README's example)").unwrap();
    let example = this[start..end].trim_end();
    assert!(
        readme.contains(example),
        "README.md's \"Use it in your tests\" must show tests/readme_example.rs as it is"
    );
}
