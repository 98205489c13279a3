# yaml-language-server: $schema=tree.schema.json
name: recognise
doc: >
  Recognise the detected objects (known, or rubbish). When a verdict is too
  unsure, look again from closer: drive to the table, look at its centre,
  observe, detect and recognise again; that look replaces the first only when
  it is sure. If it is unsure too, go on with the first look's objects (the
  closer view may not show every object the first one did: one at a near
  corner is out of it), each with the closer look's verdict where that is
  surer (it may know a can the first look took for rubbish), and the closer
  look's objects that the first did not show; the round's verification
  catches a wrong one.

params:
  table: {type: str, default: table}
  min_confidence: {type: float, default: 0.1}
  max_offset: {type: float, default: 0.05}

blackboard:
  observation: Observation
  observations: {type: "list[Observation]", default: []}
  table_seen: TableEstimate
  objects: "list[SceneObject]"
  robot_pose: Pose2D
  closer_observation: {type: Observation, doc: the look from closer}
  closer_table: TableEstimate
  closer_objects: "list[SceneObject]"

root:
  sequence:
    - set: {key: closer_objects, value: []}     # none yet this time (a closer look of an earlier round is stale)
    - selector:
        - recognize_objects: {table: "${table}", min_confidence: "${min_confidence}"}
        - sequence:
            name: look_closer
            children:
              - navigate_to: {goal: table, table: "${table}"}
              - look_at: {table: "${table}"}
              - observe: {observation: $closer_observation}
              - detect_table:
                  {learned: "${table}", max_offset: "${max_offset}", observation: $closer_observation, table: $closer_table}
              - detect_objects: {observation: $closer_observation, table: $closer_table, objects: $closer_objects}
              - recognize_objects:
                  table: "${table}"
                  min_confidence: "${min_confidence}"
                  observation: $closer_observation
                  objects: $closer_objects
              - set: {key: observation, value: $closer_observation}
              - set: {key: table_seen, value: $closer_table}
              - set: {key: objects, value: $closer_objects}
        - sequence:
            name: unsure_from_closer_too
            children:
              - combine_verdicts: {objects: $objects, other: $closer_objects}
              - log: {message: "going on with unsure verdicts: $objects", level: warning}
