# yaml-language-server: $schema=tree.schema.json
name: clean_table
doc: >
  Put a learned table back into its tidy state (the task execution of Attamimi
  et al. 2013). Each round looks at the table from the views it was learned
  from, one view at a time, and tidies what that view shows: rubbish first
  (its material decides the bin), then the debris is vacuumed, then the known
  objects go back to their places (those in place are left). Where a view cut
  an object at its border, the head then looks at it, and that look is
  tidied the same way (one another view showed whole is tidy by then). Then the debris
  the views missed is looked for from both long sides, and the table is
  verified from all the views at once; while it is not tidy the robot goes
  round again, up to max_rounds, and fails saying what is still wrong.

params:
  table: {type: str, default: table, doc: the learned table (learn_table's name)}
  max_rounds: {type: int, default: 3, doc: rounds of tidying before giving up}
  views:
    type: "list[list[float]]"
    default: [[0.0, 0.4], [0.35, 0.5], [-0.35, 0.5]]
    doc: "head poses (pan, tilt; rad) that together see the whole table top from where it was learned"
  recognition_confidence: {type: float, default: 0.1, doc: "object verdicts less sure than this are looked at again"}
  material_confidence: {type: float, default: 0.7, doc: "bin decisions less sure than this are looked at again (0.5-1)"}
  max_table_offset: {type: float, default: 0.05, doc: "metres the table may seem off its memorised place before re-localising"}
  grasp_attempts: {type: int, default: 3, doc: "tries at each pick (a slip is retried)"}
  sweep_move_aside: {type: int, default: 2, doc: "objects the sweep may set aside to reach a spill, in a round that another may follow (none in the last)"}

blackboard:
  robot_pose: Pose2D
  round: {type: int, default: 0, doc: the round under way}
  move_aside: {type: int, default: 0, doc: "objects this round's sweep may set aside"}
  views: {type: "list[list[float]]", default: [], doc: "the head poses still to look from"}
  view: {type: "list[float]", doc: "the head pose (pan, tilt) of the view being tidied"}
  cut: {type: "list[any]", default: [], doc: "where this round's views cut an object that matters (table x, y)"}
  focus: {type: any, doc: "the place of a cut object being looked at"}
  cut_again: {type: "list[any]", default: [], doc: "what the looks at cut objects cut in turn (left)"}
  observation: Observation
  observations: {type: "list[Observation]", default: []}
  table_seen: {type: TableEstimate, doc: the table as seen in the current view}
  verdict: TidyVerdict

root:
  sequence:
    - log: "cleaning table ${table} (at most ${max_rounds} rounds)"

    # Safe to drive: the arm stowed. Where are we? The laser against the room map,
    # searching wider when the robot was carried away from where it was left.
    - plan_and_move: {pose: stow, name: stow_arm}
    - selector:
        name: localise
        children:
          - localise
          - localise: {name: search_wider, search: 1.0, yaw_search: 30.0}

    - selector:
        name: rounds
        children:
          - retry:
              attempts: ${max_rounds}
              child:
                sequence:
                  name: round
                  children:
                    - set: {key: round, expr: round + 1}
                    - log: "round $round"
                    - set: {key: views, value: "${views}"}
                    - set: {key: cut, value: []}
                    - for_each:
                        name: each_view
                        items: views
                        item: view
                        on_failure: continue      # a view that fails does not stop the others
                        child:
                          subtree:
                            tree: tidy_view
                            params:
                              table: ${table}
                              recognition_confidence: ${recognition_confidence}
                              material_confidence: ${material_confidence}
                              max_table_offset: ${max_table_offset}
                              grasp_attempts: ${grasp_attempts}
                            remap: {view: $view, robot_pose: $robot_pose, cut: $cut}
                    # An object a view cut at its border is left to a view that shows it whole; none may
                    # (it straddles two views, or stands at the near edge), so the head then looks at
                    # each place where one was cut, and that look is tidied (what was tidied since stays).
                    - for_each:
                        name: each_cut
                        items: cut
                        item: focus
                        on_failure: continue
                        child:
                          subtree:
                            tree: tidy_view
                            params:
                              table: ${table}
                              recognition_confidence: ${recognition_confidence}
                              material_confidence: ${material_confidence}
                              max_table_offset: ${max_table_offset}
                              grasp_attempts: ${grasp_attempts}
                              focused: true
                            remap: {focus: $focus, robot_pose: $robot_pose, cut: $cut_again}
                    # What the views miss (behind the objects, the far end's specks) from beside the table.
                    # A grasp from a side look may knock an object out of place: only a round that
                    # another may follow sets objects aside, so the next round's views put it back.
                    - set: {key: move_aside, expr: "${sweep_move_aside} if round < ${max_rounds} else 0"}
                    - subtree:
                        tree: sweep_debris
                        params: {table: "${table}", max_table_offset: "${max_table_offset}"}
                        remap: {robot_pose: $robot_pose, move_aside: $move_aside}
                    - subtree:
                        tree: verify_table
                        params: {table: "${table}", views: "${views}"}
                        remap: {verdict: $verdict, robot_pose: $robot_pose}
          - sequence:
              name: give_up
              children:
                - log:
                    level: error
                    message: "table ${table} is still not tidy after ${max_rounds} rounds (see the last verify_tidy)"
                - fail
