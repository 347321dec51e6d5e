# Open Job Description (jobtemplate-2023-09): a Glimmer Fire bake in parts, then its render.
#
#   openjd run docs/openjd/glimmer_fire_bake.yaml --step Render --run-dependencies \
#       -p SceneFile=/farm/shot/shot.blend -p Domain=Fire -p FrameStart=1 -p FrameEnd=240 \
#       -p OutputDir=/farm/shot/fire -p RenderOutput=/farm/shot/frames/frame_
#
# Steps: BakeParts (one task per chunk of frames, all writing into OutputDir: `fire_bake --frames A-B
# --output DIR`; they may run at once on several machines), LoadBake (`fire_bake --output DIR --load --save`:
# the .blend now shows the frames and its lights are keyframed), Render (one task per chunk of frames).
# The Blender command is a parameter: a Blender with the Glimmer Fire extension enabled, or any command that
# takes Blender's arguments (the tests pass a wrapper of the bpy module). A part resumes from the saved
# state of the frame before it when that is in OutputDir, so parts run in order on one machine cost about
# one bake; on many machines each part first simulates the frames before it (about a tenth of their cost).
specificationVersion: jobtemplate-2023-09
name: "Glimmer Fire: {{Param.Domain}} in {{RawParam.SceneFile}}"
parameterDefinitions:
  - name: BlenderCommand
    type: STRING
    description: The command that runs Blender (words are split), e.g. blender or /opt/blender-4.5/blender
    default: blender
  - name: SceneFile
    type: PATH
    objectType: FILE
    dataFlow: INOUT
    description: The .blend file; LoadBake saves it showing the baked frames
  - name: Domain
    type: STRING
    description: The fire domain to bake
    default: Fire
  - name: FrameStart
    type: INT
    description: The domain's first frame (where its simulation starts)
    default: 1
  - name: FrameEnd
    type: INT
    default: 240
  - name: ChunkSize
    type: INT
    description: Frames per bake part and per render task
    default: 40
    minValue: 1
  - name: OutputDir
    type: PATH
    objectType: DIRECTORY
    dataFlow: OUT
    description: The bake's folder, on storage every machine sees (a changed bake needs a new one)
  - name: RenderOutput
    type: PATH
    dataFlow: OUT
    description: Blender's render output path (frame numbers and extension are added)
steps:
  - name: BakeParts
    parameterSpace:
      taskParameterDefinitions:
        - name: ChunkStart
          type: INT
          range: "{{Param.FrameStart}}-{{Param.FrameEnd}}:{{Param.ChunkSize}}"
    script:
      actions:
        onRun:
          command: "{{Task.File.Bake}}"
      embeddedFiles:
        - name: Bake
          type: TEXT
          runnable: true
          data: |
            #!/usr/bin/env bash
            set -euo pipefail
            first={{Task.Param.ChunkStart}}
            last=$(( first + {{Param.ChunkSize}} - 1 ))
            (( last > {{Param.FrameEnd}} )) && last={{Param.FrameEnd}}
            exec {{Param.BlenderCommand}} -b -y -c fire_bake "{{Param.SceneFile}}" --domain "{{Param.Domain}}" \
                --frames "$first-$last" --output "{{Param.OutputDir}}"
  - name: LoadBake
    dependencies:
      - dependsOn: BakeParts
    script:
      actions:
        onRun:
          command: "{{Task.File.Load}}"
      embeddedFiles:
        - name: Load
          type: TEXT
          runnable: true
          data: |
            #!/usr/bin/env bash
            set -euo pipefail
            exec {{Param.BlenderCommand}} -b -y -c fire_bake "{{Param.SceneFile}}" --domain "{{Param.Domain}}" \
                --output "{{Param.OutputDir}}" --load --save
  - name: Render
    dependencies:
      - dependsOn: LoadBake
    parameterSpace:
      taskParameterDefinitions:
        - name: ChunkStart
          type: INT
          range: "{{Param.FrameStart}}-{{Param.FrameEnd}}:{{Param.ChunkSize}}"
    script:
      actions:
        onRun:
          command: "{{Task.File.Render}}"
      embeddedFiles:
        - name: Render
          type: TEXT
          runnable: true
          data: |
            #!/usr/bin/env bash
            set -euo pipefail
            first={{Task.Param.ChunkStart}}
            last=$(( first + {{Param.ChunkSize}} - 1 ))
            (( last > {{Param.FrameEnd}} )) && last={{Param.FrameEnd}}
            exec {{Param.BlenderCommand}} -b -y "{{Param.SceneFile}}" -o "{{Param.RenderOutput}}" \
                -s "$first" -e "$last" -a
