# yaml-language-server: $schema=tree.schema.json
name: debris_from_side
doc: >
  Look for debris from one long side of the table and vacuum it: drive to
  the side facing `toward`, and from there look along the table's near
  part with each head pose in turn. A look trusts only the nearer
  `near_part` of the top's depth (the far part lies at a grazing angle,
  where its rim is taken for dirt); the other side's looks cover the rest.
  A vacuum pass moves the base, so each look starts from the side again.
  The known objects are back in their places by now; up to `move_aside` of
  them are set aside (and put back) to reach a spill. Grasping one from a
  side look now and then closes on nothing and leaves it knocked out of
  place, which only a later round puts back: clean_table gives 0 in its
  last round (with 2 in every round, seeds 7, 10 and 11 of the benchmark's
  first 18 failed so).

params:
  table: {type: str, default: table}
  toward: {type: "list[float]", default: [0.0, 5.0], doc: "a table-frame point (m) beyond the side to look from (+y side by default)"}
  heads:
    type: "list[list[float]]"
    default: [[0.42, 0.5], [0.0, 0.53], [-0.42, 0.5]]
    doc: "head poses (pan, tilt; rad) that together see the near half of the top from the side"
  near_part: {type: float, default: 0.55, doc: "share of the top's depth, from the near edge, that a look searches"}
  near_edge: {type: float, default: 0.02, doc: "metres in from the near edge a look leaves out (its rim and side face)"}
  standoff: {type: float, default: 0.25, doc: "metres from the base's front to the table edge"}
  max_table_offset: {type: float, default: 0.05}

blackboard:
  robot_pose: Pose2D
  move_aside: {type: int, default: 0, doc: "objects in the arm's way set aside (and put back) to reach a spill, at most"}
  heads: {type: "list[list[float]]", default: [], doc: "the head poses still to look with"}
  head: {type: "list[float]", doc: "the head pose (pan, tilt) of this look"}
  pan: float
  tilt: float
  observation: Observation
  observations: {type: "list[Observation]", default: []}
  table_seen: TableEstimate
  present: {type: "list[SceneObject]", doc: "the objects this look sees (detected, not recognised)"}
  debris: "list[DebrisRegion]"

root:
  sequence:
    - set: {key: heads, value: "${heads}"}
    - for_each:
        name: each_look
        items: heads
        item: head
        on_failure: continue         # a look that fails (the table not found) leaves its part to the others
        child:
          sequence:
            name: look
            children:
              - plan_and_move: {pose: stow, name: stow_arm}
              - navigate_to: {goal: table, table: "${table}", toward: "${toward}", standoff: "${standoff}"}
              - set: {key: pan, expr: "head[0]"}
              - set: {key: tilt, expr: "head[1]"}
              - look_at: {pan: $pan, tilt: $tilt}
              - observe
              - subtree:
                  tree: find_table
                  params: {table: "${table}", max_offset: "${max_table_offset}"}
                  remap: {observation: $observation, table_seen: $table_seen, robot_pose: $robot_pose}
              - detect_objects: {table: $table_seen, objects: $present}
              - detect_debris: {table: $table_seen, objects: $present, near_part: "${near_part}", near_edge: "${near_edge}"}
              - selector:
                  name: vacuum
                  children:
                    - check: {condition: "len(debris) == 0", name: no_debris}
                    - retry:
                        attempts: 2
                        child: {vacuum_regions: {table: $table_seen, objects: $present, move_aside: $move_aside}}
