# yaml-language-server: $schema=tree.schema.json
name: tidy_view
doc: >
  Tidy what one view of the table shows: drive back to where the table is
  looked at from, turn the head to the view, observe, find the table, detect
  and recognise the objects, throw the rubbish away, vacuum the debris, put
  the known objects back (one that could not go is tried once more after the
  others). The objects are handled in two passes so that the
  rubbish is gone before a known object needs the place it stands on, and an
  object this view shows only in part (cut by the image border: its place,
  size and label are not to be trusted) is left to a view that shows it; the
  debris is then looked for from the viewpoint again. Where the view cuts an
  object that matters (rubbish, or a known object out of place) it is noted
  in `cut`; clean_table looks at each such place afterwards with this tree
  `focused`: the head turned at the place, so that the object shows whole
  (no fixed view shows an object that straddles two views' borders, or one
  at the near edge whole), and what that look shows is tidied the same way,
  its debris left to the views and the sweep.

params:
  table: {type: str, default: table}
  recognition_confidence: {type: float, default: 0.1}
  material_confidence: {type: float, default: 0.7}
  max_table_offset: {type: float, default: 0.05}
  grasp_attempts: {type: int, default: 3}
  focused: {type: bool, default: false, doc: "look at the table point `focus` instead of the head pose `view`"}

blackboard:
  view: {type: "list[float]", doc: "head pan and tilt (rad)"}
  focus: {type: any, default: [0.0, 0.0], doc: "focused: the point (x, y; table frame, m) to turn the head at"}
  cut: {type: "list[any]", default: [], doc: "where this look cut an object that matters at its border (x, y)"}
  pan: float
  tilt: float
  robot_pose: Pose2D
  observation: Observation
  observations: {type: "list[Observation]", default: []}
  table_seen: TableEstimate
  objects: "list[SceneObject]"
  unplaced: {type: "list[SceneObject]", default: [], doc: "known objects whose restore failed, where they were left"}
  present: {type: "list[SceneObject]", doc: "the objects on the table when the debris is looked for (detected, not recognised)"}
  object: SceneObject
  debris: "list[DebrisRegion]"

root:
  sequence:
    - subtree: {tree: go_to_viewpoint, params: {table: "${table}"}, remap: {robot_pose: $robot_pose}}
    - selector:
        name: aim
        children:
          - sequence:
              name: at_the_view
              children:
                - check: {condition: "not ${focused}", name: a_view}
                - set: {key: pan, expr: "view[0]"}
                - set: {key: tilt, expr: "view[1]"}
                - look_at: {pan: $pan, tilt: $tilt}
          - sequence:
              name: at_the_cut
              children:
                - check: {condition: "${focused}", name: focused}
                - look_at: {table: "${table}", at: $focus}
    - observe

    - subtree:
        tree: find_table
        params: {table: "${table}", max_offset: "${max_table_offset}"}
        remap: {observation: $observation, table_seen: $table_seen, robot_pose: $robot_pose}

    - detect_objects: {table: $table_seen}
    - subtree:
        tree: recognise
        params: {table: "${table}", min_confidence: "${recognition_confidence}", max_offset: "${max_table_offset}"}
        remap: {observation: $observation, table_seen: $table_seen, objects: $objects, robot_pose: $robot_pose}

    # Rubbish out. discard looks at each item from close first: one it then recognises as a known
    # object stays, and comes back into `objects` known, for the known pass below to put back.
    - for_each:
        name: rubbish
        items: objects
        item: object
        on_failure: continue
        child:
          selector:
            - check: {condition: "object.label is not None", name: is_known}   # known: the next pass
            - sequence:           # cut by the image border: another view, or a look at it (cut)
                name: seen_in_part
                children:
                  - check: {condition: "object.partial", name: cut_off}
                  - set: {key: cut, expr: "cut + [object.position]"}
            - subtree:
                tree: discard_rubbish
                params:
                  table: ${table}
                  min_confidence: ${material_confidence}
                  attempts: ${grasp_attempts}
                remap: {object: $object, objects: $objects, table_seen: $table_seen, observation: $observation,
                        robot_pose: $robot_pose}

    # Debris in this view, looked for afresh from the viewpoint once the rubbish is gone
    # (picking moved the base and the head), and vacuumed before the known objects go back:
    # a spill on a tidy place would be covered by its object. What is present now is kept
    # apart from the recognised objects the known pass still needs; the objects' pixels are
    # left out (what they hide shows next round).
    - selector:
        name: debris_here
        children:
          - check: {condition: "${focused}", name: focused}      # a look at a cut object: its debris is the views'
          - force_success:            # a view whose debris could not be handled still puts its objects back
              child:
                sequence:
                  name: debris
                  children:
                    - sequence:
                        name: look_for_debris
                        children:
                          - subtree: {tree: go_to_viewpoint, params: {table: "${table}"}, remap: {robot_pose: $robot_pose}}
                          - look_at: {pan: $pan, tilt: $tilt}
                          - observe
                          - subtree:
                              tree: find_table
                              params: {table: "${table}", max_offset: "${max_table_offset}"}
                              remap: {observation: $observation, table_seen: $table_seen, robot_pose: $robot_pose}
                          - detect_objects: {table: $table_seen, objects: $present}
                          - detect_debris: {table: $table_seen, objects: $present}
                    - selector:
                        name: vacuum
                        children:
                          - check: {condition: "len(debris) == 0", name: no_debris}
                          - retry:
                              attempts: 2
                              child: {vacuum_regions: {table: $table_seen, objects: $present}}

    # Known objects back to their places. One whose place is taken (by another that is out of
    # place too), or that cannot be reached past a neighbour, is tried once more after the
    # others have moved: restore_object leaves it where it set it down in `object`.
    - set: {key: unplaced, value: []}
    - for_each:
        name: known_objects
        items: objects
        item: object
        on_failure: continue
        child:
          selector:
            - check: {condition: "object.label is None", name: is_rubbish}    # thrown away already
            - check: {condition: "object.in_place is True", name: in_place}     # nothing to do, nor to look at
            - sequence:
                name: seen_in_part
                children:
                  - check: {condition: "object.partial", name: cut_off}
                  - set: {key: cut, expr: "cut + [object.position]"}
            - subtree:
                tree: restore_known
                params: {attempts: "${grasp_attempts}"}
                remap: {object: $object, objects: $objects, table_seen: $table_seen}
            - sequence:
                name: try_later
                children:
                  - set: {key: unplaced, expr: "unplaced + [object]"}
                  - fail
    - for_each:
        name: known_objects_again
        items: unplaced
        item: object
        on_failure: continue
        child:
          subtree:
            tree: restore_known
            params: {attempts: "${grasp_attempts}"}
            remap: {object: $object, objects: $objects, table_seen: $table_seen}
