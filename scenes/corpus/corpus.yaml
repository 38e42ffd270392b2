# The corpus: scenes beyond our own tunnels (docs/corpus.md). Mesh scenes are fetched and built by
# `python scripts/fetch_corpus.py`; generated mines are a size and a seed, written on demand.
# Use any of them as `corpus:NAME` wherever a scene name is taken.

subt: &subt
  repo: osrf/subt
  commit: 62c3212938f279b94404a3bcb4bf8882e9ee1284
  authors: Open Robotics (Carlos Aguero, Cole Biesemeyer, Louise Poubel, Ian Chen, Tetsuya Idota)
  licence: Apache License 2.0 (the repository's licence); Open Robotics publishes the same SubT tiles on Gazebo Fuel under CC BY 4.0
  licence_file: LICENSE
  licence_note: >
    The DARPA Subterranean Challenge virtual tiles and worlds are Open Robotics' work for DARPA. This
    scene keeps their geometry only (collision meshes and floor boxes), placed by the world file's
    poses. Attribution: "DARPA SubT virtual tiles, Open Robotics (osrf/subt)".

meshes:
  lava-tube-indian:
    description: "Indian Tunnel lava tube (Craters of the Moon, Idaho), Open Robotics' model of the real tube: about 100 m long, up to 40 m wide, one closed mesh."
    source:
      <<: *subt
      files: [subt_gazebo/models/indian_tunnel/indian_tunnel.dae]
    build: {kind: mesh, file: subt_gazebo/models/indian_tunnel/indian_tunnel.dae}
    robot: {endurance_s: 1800}
  subt-tunnel-entry:
    description: "DARPA SubT tunnel practice world 1, entry section: the descending drift from the portal, a 4-way junction and its side drifts (11 tiles of 20 m)."
    source:
      <<: *subt
      files: [subt_gazebo/worlds/tunnel_practice_1.world, "subt_gazebo/models/tunnel_tile_{1,2,5,6}/ (model.sdf, meshes/*.dae)"]
    build:
      kind: sdf-world
      world: subt_gazebo/worlds/tunnel_practice_1.world
      models: subt_gazebo/models
      models_pattern: "tunnel_tile_"
      section: {min: [15, -25, -50], max: [165, 25, 10]}
    robot: {endurance_s: 1800}
  subt-tunnel-loops:
    description: "DARPA SubT tunnel practice world 1, north section: a loop of drifts, junctions and two dead ends closed by blockers (14 tiles)."
    source:
      <<: *subt
      files: [subt_gazebo/worlds/tunnel_practice_1.world, "subt_gazebo/models/tunnel_tile_{1,2,4,5,blocker}/"]
    build:
      kind: sdf-world
      world: subt_gazebo/worlds/tunnel_practice_1.world
      models: subt_gazebo/models
      models_pattern: "tunnel_tile_"
      section: {min: [75, 15, -50], max: [185, 85, 10]}
    robot: {endurance_s: 1800}
  subt-tunnel-south:
    description: "DARPA SubT tunnel practice world 1, south section: ramps down 20 m, a junction, parallel drifts and blocked dead ends (17 tiles)."
    source:
      <<: *subt
      files: [subt_gazebo/worlds/tunnel_practice_1.world, "subt_gazebo/models/tunnel_tile_{1,2,5,6,7,blocker}/"]
    build:
      kind: sdf-world
      world: subt_gazebo/worlds/tunnel_practice_1.world
      models: subt_gazebo/models
      models_pattern: "tunnel_tile_"
      section: {min: [115, -95, -50], max: [245, -15, 10]}
    robot: {endurance_s: 2400}
  subt-cave-west:
    description: "DARPA SubT early cave world (random tiled cave, seed 2332740), west section: 20 rough cave tiles of 20 m, caverns and blocked ends."
    source:
      <<: *subt
      files: [subt_gazebo/worlds/cave.world, "subt_gazebo/models/cave_tile_{1..10,blocker}/ (model.sdf, meshes/*.obj)"]
    build:
      kind: sdf-world
      world: subt_gazebo/worlds/cave.world
      models: subt_gazebo/models
      section: {min: [9, -51, -50], max: [91, 51, 50]}
      models_pattern: "cave_tile_"
    robot: {endurance_s: 2400}

generated:
  - {size: small, seed: 101}
  - {size: small, seed: 102}
  - {size: small, seed: 103}
  - {size: small, seed: 104}
  - {size: small, seed: 105}
  - {size: small, seed: 106}
  - {size: medium, seed: 201}
  - {size: medium, seed: 202}
  - {size: medium, seed: 203}
  - {size: medium, seed: 204}
  - {size: medium, seed: 205}
  - {size: medium, seed: 206}
  - {size: medium, seed: 207}
  - {size: large, seed: 301}
  - {size: large, seed: 302}
  - {size: large, seed: 303}
