specificationVersion: jobtemplate-2023-09
# satrender on any Open Job Description engine (AWS Deadline Cloud, or `openjd run` on one
# machine). Step RenderTiles renders every (frame, tile) pair as its own task with
# `satrender render --tile I --tiles TX,TY`; step Assemble then joins each frame's tiles
# with `satrender assemble` into OutputDir/frame.NNNN.exr, bit-identical to a full render.
#
# Run locally (README, "Rendering on a farm"):
#   openjd run farm/openjd/render.yaml --step Assemble --run-dependencies \
#     -p Scene=$PWD/scenes/default.glb -p OutputDir=$PWD/out -p TilesX=3 -p TilesY=2
#
# Frames: frame F is rendered at time F / Fps seconds of the file's animation
# (`satrender render --frame F --fps Fps`; a file without animation gives the same still).
name: "satrender {{RawParam.Scene}}"
parameterDefinitions:
  - name: Satrender
    type: STRING
    description: The satrender binary (a name on PATH or an absolute path).
    default: satrender
  - name: Scene
    type: PATH
    objectType: FILE
    dataFlow: IN
    description: The glTF 2.0 scene (.gltf or .glb).
  - name: OutputDir
    type: PATH
    objectType: DIRECTORY
    dataFlow: OUT
    description: Receives frame.NNNN.exr per frame; tiles go to OutputDir/tiles.
  - name: Width
    type: INT
    default: 1920
    minValue: 1
  - name: Height
    type: INT
    default: 1080
    minValue: 1
  - name: TilesX
    type: INT
    description: Tile columns per frame.
    default: 2
    minValue: 1
  - name: TilesY
    type: INT
    description: Tile rows per frame.
    default: 2
    minValue: 1
  - name: FrameStart
    type: INT
    default: 1
    minValue: 0
  - name: FrameEnd
    type: INT
    default: 1
    minValue: 0
  - name: Fps
    type: FLOAT
    description: Frames per second; frame F shows the animation at F / Fps seconds.
    default: 24
    minValue: 0.001
  - name: Spp
    type: INT
    description: Samples per pixel (satrender render --spp).
    default: 1
    minValue: 1
  - name: Aov
    type: STRING
    description: AOVs, comma separated (satrender render --aov), e.g. all.
    default: ""
  - name: RenderArgs
    type: STRING
    description: >-
      Further satrender render options, split at spaces (e.g. "--camera 0 --filter ewa").
      Every tile of a frame must get the same options.
    default: ""
    maxLength: 4096
steps:
  - name: RenderTiles
    parameterSpace:
      taskParameterDefinitions:
        - name: Frame
          type: INT
          range: "{{Param.FrameStart}}-{{Param.FrameEnd}}"
        # Two 1-based axes: the 2023-09 format strings have no arithmetic for TilesX*TilesY.
        - name: TileX
          type: INT
          range: "1-{{Param.TilesX}}"
        - name: TileY
          type: INT
          range: "1-{{Param.TilesY}}"
      combination: "Frame * TileY * TileX"
    script:
      actions:
        onRun:
          command: bash
          args: ["{{Task.File.Render}}"]
      embeddedFiles:
        - name: Render
          type: TEXT
          data: |
            set -euo pipefail
            frame=$(printf '%04d' '{{Task.Param.Frame}}')
            tile=$(( ({{Task.Param.TileY}} - 1) * {{Param.TilesX}} + {{Task.Param.TileX}} - 1 ))
            mkdir -p '{{Param.OutputDir}}/tiles'
            # RenderArgs is split at spaces on purpose (pass-through options).
            # shellcheck disable=SC2086
            exec '{{Param.Satrender}}' render '{{Param.Scene}}' \
              -o "{{Param.OutputDir}}/tiles/frame.$frame.tile.$tile.exr" \
              --width {{Param.Width}} --height {{Param.Height}} \
              --tile "$tile" --tiles {{Param.TilesX}},{{Param.TilesY}} \
              --frame '{{Task.Param.Frame}}' --fps '{{Param.Fps}}' \
              --spp {{Param.Spp}} --aov '{{Param.Aov}}' {{Param.RenderArgs}}
  - name: Assemble
    dependencies:
      - dependsOn: RenderTiles
    parameterSpace:
      taskParameterDefinitions:
        - name: Frame
          type: INT
          range: "{{Param.FrameStart}}-{{Param.FrameEnd}}"
    script:
      actions:
        onRun:
          command: bash
          args: ["{{Task.File.Assemble}}"]
      embeddedFiles:
        - name: Assemble
          type: TEXT
          data: |
            set -euo pipefail
            frame=$(printf '%04d' '{{Task.Param.Frame}}')
            tiles=()
            for ((i = 0; i < {{Param.TilesX}} * {{Param.TilesY}}; i++)); do
              tiles+=("{{Param.OutputDir}}/tiles/frame.$frame.tile.$i.exr")
            done
            # Every expected tile is named: a missing one is an error naming the file.
            '{{Param.Satrender}}' assemble -o "{{Param.OutputDir}}/frame.$frame.exr" "${tiles[@]}"
            rm -f "${tiles[@]}"
