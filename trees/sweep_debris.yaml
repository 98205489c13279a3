# yaml-language-server: $schema=tree.schema.json
name: sweep_debris
doc: >
  Look for debris from both long sides of the table and vacuum it. The
  views the table was learned from look along it from one end: objects hide
  what lies behind them, and the far end shows spills a few pixels wide.
  From beside the table every part of the top is near one side and in
  front of the objects on it. A side the robot cannot reach (a wall, a
  chair) is left out; what it would have seen is left to the next round's
  views.

params:
  table: {type: str, default: table}
  max_table_offset: {type: float, default: 0.05}

blackboard:
  robot_pose: Pose2D
  move_aside: {type: int, default: 0, doc: "objects in the arm's way a side may set aside (and put back) to reach a spill"}

root:
  sequence:
    - force_success:
        name: side_plus_y
        child:
          subtree:
            tree: debris_from_side
            params: {table: "${table}", toward: [0.0, 5.0], max_table_offset: "${max_table_offset}"}
            remap: {robot_pose: $robot_pose, move_aside: $move_aside}
    - force_success:
        name: side_minus_y
        child:
          subtree:
            tree: debris_from_side
            params: {table: "${table}", toward: [0.0, -5.0], max_table_offset: "${max_table_offset}"}
            remap: {robot_pose: $robot_pose, move_aside: $move_aside}
