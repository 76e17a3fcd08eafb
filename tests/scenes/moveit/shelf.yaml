name: shelf_scene
robot_model_name: kr16
robot_state:
  joint_state:
    name: [A1, A2]
    position: [0.1, -0.5]
world:
  collision_objects:
    - header: {frame_id: world}
      id: table
      pose:
        position: {x: 0.6, y: 0.0, z: 0.4}
        orientation: {x: 0.0, y: 0.0, z: 0.7071067811865476, w: 0.7071067811865476}
      primitives:
        - {type: 1, dimensions: [1.2, 0.8, 0.05]}
        - {type: 3, dimensions: [0.8, 0.05]}
      primitive_poses:
        - {position: {x: 0.0, y: 0.0, z: 0.1}, orientation: {x: 0, y: 0, z: 0, w: 1}}
        - {position: {x: 0.5, y: 0.3, z: -0.3}, orientation: {x: 0.7071067811865476, y: 0, z: 0, w: 0.7071067811865476}}
      operation: 0
    - header: {frame_id: world}
      id: ball
      pose: {position: {x: 0.0, y: 0.5, z: 1.0}, orientation: {x: 0, y: 0, z: 0, w: 1}}
      primitives: [{type: 2, dimensions: [0.1]}]
      primitive_poses: [{position: {x: 0, y: 0, z: 0}, orientation: {x: 0, y: 0, z: 0, w: 1}}]
    - header: {frame_id: world}
      id: tetra
      pose: {position: {x: 1.0, y: 1.0, z: 0.0}, orientation: {x: 0, y: 0, z: 0, w: 1}}
      meshes:
        - vertices: [{x: 0, y: 0, z: 0}, {x: 0.2, y: 0, z: 0}, {x: 0, y: 0.2, z: 0}, {x: 0, y: 0, z: 0.2}]
          triangles: [{vertex_indices: [0, 1, 2]}, {vertex_indices: [0, 1, 3]}, {vertex_indices: [0, 2, 3]}, {vertex_indices: [1, 2, 3]}]
      mesh_poses: [{position: {x: 0, y: 0, z: 0}, orientation: {x: 0, y: 0, z: 0, w: 1}}]
