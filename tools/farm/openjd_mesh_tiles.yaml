# Open Job Description template: meshes a frame range with vdb_aniso_mesh, each frame as
# Tiles (NxMxK) tile tasks (--tile I/N, a partial each) and a merge task per frame (--merge)
# once every tile task of the job is done, then checks that every frame was written.
#   openjd run tools/farm/openjd_mesh_tiles.yaml --step CheckFrames --run-dependencies \
#       -p CacheInput='cache/fluid.$F4.h5part' -p VdbOutput='mesh/fluid.$F4.vdb' -p Frames=1-240 \
#       -p Tiles=2x2x2 -p TileCount=8
# Steps: CheckOptions -> MeshTiles (tasks: Frame x Tile, Tile 1..TileCount: the mesher's tile
# Tile - 1) -> Merge (one task per frame) -> CheckFrames. TileCount must be N*M*K of Tiles (the
# mesher refuses another, exit 2). Task logic: openjd_mesh_task.sh in FarmTools; the untiled
# template is openjd_mesh.yaml.
specificationVersion: jobtemplate-2023-09
name: "vdb_aniso_mesh tiles {{Param.Tiles}} {{Param.Frames}}"
description: vdb_aniso_mesh tile tasks per frame, a merge per frame (exit codes 3 input or missing tile, 4 output, 5 interrupted), then a check.
parameterDefinitions:
  - name: CacheInput
    type: PATH
    objectType: FILE
    dataFlow: IN
    description: Per-frame particle cache with a frame token, e.g. cache/fluid.$F4.h5part
  - name: VdbOutput
    type: PATH
    objectType: FILE
    dataFlow: OUT
    default: ""
    description: Level set output with a frame token, e.g. mesh/fluid.$F4.vdb (empty - none)
  - name: ObjOutput
    type: PATH
    objectType: FILE
    dataFlow: OUT
    default: ""
    description: OBJ mesh output with a frame token, e.g. mesh/fluid.$F4.obj (empty - none)
  - name: Frames
    type: STRING
    default: "1-240"
    description: Frames, OpenJD range syntax - 1-240, 1-240:2, 1-10,20
  - name: MeshArgs
    type: STRING
    default: ""
    description: More vdb_aniso_mesh options, split at spaces, e.g. --voxel-size 0.5r --density
  - name: Mesher
    type: STRING
    default: vdb_aniso_mesh
    description: The vdb_aniso_mesh executable (on the worker's PATH, or an absolute path)
  - name: Threads
    type: INT
    default: 0
    minValue: 0
    description: Threads per task; 0 - every core of the worker
  - name: TaskTimeout
    type: INT
    default: 3600
    minValue: 1
    description: Seconds a Mesh task may run; then SIGTERM, SIGKILL 10 s later, and the task fails (a hung input or output)
  - name: Tiles
    type: STRING
    default: "2x2x2"
    description: Tiles of each frame, NxMxK (vdb_aniso_mesh --tiles)
  - name: TileCount
    type: INT
    default: 8
    minValue: 2
    description: N*M*K of Tiles (the tile tasks of a frame)
  - name: FarmTools
    type: PATH
    objectType: DIRECTORY
    dataFlow: IN
    default: "."
    description: Folder holding openjd_mesh_task.sh and check_frames.py (default - this template's folder, tools/farm)
steps:
  - name: CheckOptions
    script:
      actions:
        onRun:
          command: bash
          # Frame: the whole range (OpenJD syntax): --check checks the paths of every frame, reads no file.
          args: ["{{Param.FarmTools}}/openjd_mesh_task.sh", "check", "{{Param.Mesher}}", "{{Param.CacheInput}}",
                 "{{Param.VdbOutput}}", "{{Param.ObjOutput}}", "{{Param.Threads}}", "{{Task.Param.Frame}}",
                 "{{Param.TaskTimeout}}", "{{Param.MeshArgs}}", "{{Param.Tiles}}", "merge"]
    parameterSpace:
      taskParameterDefinitions:
        - name: Frame
          type: STRING
          range: ["{{Param.Frames}}"]
  - name: MeshTiles
    dependencies:
      - dependsOn: CheckOptions
    parameterSpace:
      taskParameterDefinitions:
        - name: Frame
          type: INT
          range: "{{Param.Frames}}"
        - name: Tile
          type: INT
          range: "1-{{Param.TileCount}}"
    script:
      actions:
        onRun:
          command: bash
          # Values go in as arguments, never pasted into the script text (paths may hold quotes).
          args: ["{{Param.FarmTools}}/openjd_mesh_task.sh", "mesh", "{{Param.Mesher}}", "{{Param.CacheInput}}",
                 "{{Param.VdbOutput}}", "{{Param.ObjOutput}}", "{{Param.Threads}}", "{{Task.Param.Frame}}",
                 "{{Param.TaskTimeout}}", "{{Param.MeshArgs}}", "{{Param.Tiles}}", "{{Task.Param.Tile}}"]
          cancelation:
            mode: NOTIFY_THEN_TERMINATE   # SIGTERM: the mesher stops cleanly (exit 5), SIGKILL 30 s later
            notifyPeriodInSeconds: 30
  - name: Merge
    dependencies:
      - dependsOn: MeshTiles
    parameterSpace:
      taskParameterDefinitions:
        - name: Frame
          type: INT
          range: "{{Param.Frames}}"
    script:
      actions:
        onRun:
          command: bash
          # Values go in as arguments, never pasted into the script text (paths may hold quotes).
          args: ["{{Param.FarmTools}}/openjd_mesh_task.sh", "mesh", "{{Param.Mesher}}", "{{Param.CacheInput}}",
                 "{{Param.VdbOutput}}", "{{Param.ObjOutput}}", "{{Param.Threads}}", "{{Task.Param.Frame}}",
                 "{{Param.TaskTimeout}}", "{{Param.MeshArgs}}", "{{Param.Tiles}}", "merge"]
          cancelation:
            mode: NOTIFY_THEN_TERMINATE   # SIGTERM: the mesher stops cleanly (exit 5), SIGKILL 30 s later
            notifyPeriodInSeconds: 30
  - name: CheckFrames
    dependencies:
      - dependsOn: Merge
    script:
      actions:
        onRun:
          command: bash
          args: ["{{Task.File.Check}}", "{{Param.FarmTools}}", "{{Param.Frames}}", "{{Param.VdbOutput}}",
                 "{{Param.ObjOutput}}"]
      embeddedFiles:
        - name: Check
          type: TEXT
          data: |
            set -euo pipefail
            outputs=()
            for o in "$3" "$4"; do [ -z "$o" ] || outputs+=("$o"); done
            exec python3 "$1/check_frames.py" --frames "$2" ${outputs[@]+"${outputs[@]}"}
