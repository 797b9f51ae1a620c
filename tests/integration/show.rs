//! `rivet show`: four views of the cell, every hole marked with its id and normal in each.

use crate::common;

use common::{rivet, scratch};

#[test]
fn show_draws_four_views_with_every_hole_marked() {
    let out = scratch("cell.svg", "");
    let o = rivet(&["show", "--q", "-0.3,-0.785,0,-2.356,0,1.571,0.785", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed SVG");
    let views: Vec<roxmltree::Node> = doc.descendants().filter(|n| n.attribute("data-view").is_some()).collect();
    assert_eq!(views.len(), 4);
    let ids: Vec<String> = rivet::task::default_task().scene.holes.iter().map(|h| h.id.clone()).collect();
    for v in &views {
        let labels: Vec<&str> = v.descendants().filter(|n| n.has_tag_name("text")).filter_map(|n| n.text()).collect();
        for id in &ids {
            assert!(labels.contains(&id.as_str()), "{id} labelled in {:?}", v.attribute("data-view"));
        }
        let arrows = v.descendants().filter(|n| n.has_tag_name("line") && n.attribute("marker-end").is_some()).count();
        assert_eq!(arrows, ids.len(), "one normal arrow per hole");
        let markers = v.descendants().filter(|n| n.has_tag_name("circle")).count();
        assert_eq!(markers, ids.len(), "one marker per hole");
    }
    // The legend names the scene's own groups.
    let legend: Vec<&str> = doc.root_element().children().filter(|n| n.has_tag_name("text")).filter_map(|n| n.text()).collect();
    assert_eq!(legend, ["top", "middle", "bottom"]);
    // HTML holds the same picture; another extension is refused.
    let html = scratch("cell.html", "");
    assert!(rivet(&["show", "--out", html.to_str().unwrap()]).status.success());
    assert!(std::fs::read_to_string(&html).unwrap().contains("data-view=\"free\""));
    let o = rivet(&["show", "--out", scratch("cell.png", "").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains(".svg or .html"));
}

#[test]
fn show_on_a_mesh_scene_marks_each_hole_with_the_surface_it_lies_on() {
    let out = scratch("mesh-cell.svg", "");
    let task = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/show/task.toml");
    let o = rivet(&["show", "--task", task.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed SVG");
    let dots: Vec<roxmltree::Node> = doc.descendants().filter(|n| n.attribute("data-hole").is_some()).collect();
    assert_eq!(dots.len(), 4 * 12, "every hole in every view");
    // Obstacle 1 is the wall (an OBJ mesh); every hole lies on its face, which faces the front view.
    assert!(dots.iter().all(|d| d.attribute("data-on") == Some("1")));
    let front = doc.descendants().find(|n| n.attribute("data-view") == Some("front (along +x)")).unwrap();
    assert_eq!(front.descendants().filter(|n| n.attribute("data-facing").is_some()).count(), 12);
    assert!(doc.descendants().any(|n| n.attribute("data-o") == Some("1")), "the wall's polygons are tagged");
}

#[test]
fn pictures_frame_every_obstacle_but_background_slabs_and_every_hole() {
    use rivet::report::draw::{Camera, Stage};
    let task = rivet::task::load_task_file(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/show/task.toml"))).unwrap();
    let stage = Stage::new(&task.robot, &task.scene).unwrap();
    let q = vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let camera = Camera::framing(nalgebra::Vector3::new(-1.0, -0.35, 0.7), &stage.frame_points(&[q]), 560.0, 420.0);
    let inside = |p: &nalgebra::Vector3<f64>| {
        let (x, y, _) = camera.project(p);
        (0.0..=560.0).contains(&x) && (0.0..=420.0).contains(&y)
    };
    // The clamp (a small box at the wall's corner) and the wall's corners, whole.
    for o in task.scene.obstacles.iter().filter(|o| o.name != "floor") {
        let pose = &o.world_from_obstacle;
        let local: Vec<nalgebra::Vector3<f64>> = match &o.shape {
            rivet::task::ObstacleShape::Box { size } => (0..8).map(|k| nalgebra::Vector3::new(if k & 1 == 0 { -size[0] } else { size[0] }, if k & 2 == 0 { -size[1] } else { size[1] }, if k & 4 == 0 { -size[2] } else { size[2] }) / 2.0).collect(),
            rivet::task::ObstacleShape::Mesh { mesh, .. } => mesh.vertices.iter().map(|v| nalgebra::Vector3::new(v[0], v[1], v[2])).collect(),
            _ => vec![nalgebra::Vector3::zeros()],
        };
        let corners: Vec<nalgebra::Vector3<f64>> = local.iter().map(|p| pose.transform_point(p)).collect();
        assert!(corners.iter().all(inside), "{} framed whole", o.name);
    }
    assert!(task.scene.holes.iter().all(|h| inside(&h.position)));
}
