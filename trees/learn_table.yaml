# yaml-language-server: $schema=tree.schema.json
name: learn_table
doc: >
  The learning phase (Attamimi et al. 2013): run once while the table is tidy,
  with the robot standing in front of it, facing it, about 0.5 m from its edge.
  Maps the room with the laser (the pose it stands in becomes the map frame),
  observes the tidy table from several head poses there and from closer, and
  its two ends and its objects from beside it, learns it (its pose, size and height, the clean
  top's colour/NIR GMM for debris, every object on it from all its views, and
  each object's place), stores where
  the bins stand, and checks that the table seen again from where clean_table
  looks at it is the tidy state memorised.

params:
  table: {type: str, default: table, doc: the name to memorise the table under}
  # Where the bins stand, as the operator measures it: the centre of each in the
  # table frame (x along the table's length from its centre, y to its left; metres).
  # teach_bins snaps each onto the bin the laser sees within bin_snap. The defaults are
  # the simulated site's: both bins 35 cm short of the near end of a 1.2 x 0.8 m table,
  # 45 cm out from its sides.
  burnable: {type: "list[float]", default: [-0.95, 0.85], doc: "the burnable bin's centre, table frame x, y (m)"}
  unburnable: {type: "list[float]", default: [-0.95, -0.85], doc: "the unburnable bin's centre, table frame x, y (m)"}
  bin_snap:
    type: float
    default: 0.25
    doc: >
      metres from the given position within which a bin the laser sees is taken
      for it (the learned table's centre is that of the top the camera saw, which
      may be some centimetres from the one the operator measured from)
  views:
    type: "list[list[float]]"
    default: [[0.0, 0.35], [0.0, 0.6], [0.35, 0.5], [-0.35, 0.5]]
    doc: "head poses (pan, tilt; rad) to observe the tidy table from: far and near half, left and right"
  end_views:
    type: "list[list[float]]"
    default: [[0.7, 0.45], [-0.7, 0.45]]
    doc: "head poses (pan, tilt; rad) that see the table's two ends from beside its middle"
  side_views:
    type: "list[list[float]]"
    default: [[0.4, 0.45], [0.0, 0.5], [-0.4, 0.45]]
    doc: "head poses (pan, tilt; rad) that see the objects from beside the table, as the views from its end cannot all"
  names:
    type: "list[str] | None"
    default: null
    doc: "the objects' names, left to right as the first view shows them; null: named by colour and shape"

blackboard:
  robot_pose: Pose2D
  observation: Observation
  observations: {type: "list[Observation]", default: [], doc: the views learning is made from}
  extent: {type: "list[Observation]", default: [], doc: "views of the table's ends, for its extent only"}
  across: {type: "list[Observation]", default: [], doc: "views from beside the table, for its objects only"}
  moved: {type: bool, default: false, doc: "the step to a closer view was made (a learning after it must succeed)"}
  verdict: TidyVerdict

root:
  sequence:
    - log: "learning table ${table}: map the room, look at the tidy table, memorise it"

    # The arm hangs stowed, out of the camera's view and inside what navigation plans for.
    - plan_and_move: {pose: stow, name: stow_arm}

    # One turn in place with the laser: the room's map. The pose the robot
    # stands in is the origin of the map frame every memorised pose is in.
    - map_room

    - observe:
        name: observe_from_start
        heads: ${views}
        append: true
    - learn_table: {name: first_look, table: "${table}", names: "${names}"}

    # From where it starts, the camera does not reach the far end of a long table
    # top: step up to the table (docked at its nearest side), look again, and learn
    # the table once more from all the views. In a room too cramped to step up
    # (no side to dock at), what the start's views show is what is learned; a
    # learning that fails after the step fails the run.
    - set: {key: moved, value: false}
    - selector:
        name: closer
        children:
          - sequence:
              name: from_closer
              children:
                - navigate_to: {goal: table, table: "${table}", name: step_up}
                - set: {key: moved, value: true}
                - observe:
                    name: observe_from_closer
                    heads: ${views}
                    append: true
                - learn_table: {name: memorise, table: "${table}", names: "${names}"}
          - sequence:
              name: no_room_to_step_up
              children:
                - check: {condition: "not moved", name: stood_still}
                - log:
                    level: warning
                    message: "no room to step up to table ${table}: learned from where the robot stands"

    # Nor does the TOF camera see the far end of a dark top from there (a walnut top 1.4 m
    # long comes out 3-10 cm short), and clean_table would take that end, seen from beside
    # the table, for the robot not being where it thinks. From beside the table both ends
    # are near: look at each, and learn the table again with them for its extent.
    # From beside the table the objects are seen across it, too: one that stands behind
    # another in every view from its end is in front from here (seeds 13, 31 and 47 of the
    # cleaning benchmark had one or two hidden so, never learned, thrown away once moved).
    - set: {key: moved, value: false}
    - selector:
        name: beside
        children:
          - sequence:
              name: from_beside
              children:
                - navigate_to: {goal: table, table: "${table}", toward: [0.0, 5.0], standoff: 0.25, name: step_beside}
                - set: {key: moved, value: true}
                - observe: {name: observe_ends, heads: "${end_views}", observations: $extent}
                - observe: {name: observe_beside, heads: "${side_views}", observations: $across}
                - learn_table: {name: memorise_extent, table: "${table}", names: "${names}"}
          - sequence:
              name: no_room_beside
              children:
                - check: {condition: "not moved", name: stood_still}
                - log:
                    level: warning
                    message: "no room beside table ${table}: its ends and the objects behind others are not learned"

    # Bins: the operator's measurements in the table frame, snapped onto the bins the laser sees.
    - teach_bins:
        table: ${table}
        burnable: ${burnable}
        unburnable: ${unburnable}
        refine_radius: ${bin_snap}

    # Check what was learned: the table seen now from where clean_table looks should be
    # the tidy state memorised. What is memorised stays either way; a table that does not
    # verify tidy now will not verify tidy after cleaning either, so the operator is told.
    - subtree: {tree: go_to_viewpoint, params: {table: "${table}"}, remap: {robot_pose: $robot_pose}}
    - observe: {name: observe_again, heads: "${views}"}
    - selector:
        name: check_learned
        children:
          - verify_tidy: {table: "${table}"}
          - log:
              level: warning
              message: >-
                the tidy table does not verify tidy from where clean_table looks
                ($verdict): clean_table will report it untidy too; learn it again
                with other views or names
    - log: "learned ${table}"
