# The bad-input corpus: every case runs `dmgplan ARGS` as a subprocess (tests/cli/test_corpus.py).
#
#   id:      unique name
#   args:    the command line after `dmgplan` (shell words). Placeholders: {files} = tests/corpus/files,
#            {tmp} = a fresh folder for the case (also the working directory), {out} = {tmp}/out.json.
#   exit:    expected exit code: 0 ok, 1 infeasible, 2 bad input
#   phrase:  a piece of stderr (case-insensitive) that must be there -- the message names the problem
#   lines:   "one" (the default) or "many" (batches, click's usage errors). "one": stderr ends with
#            the only `dmgplan: error:` line; before it only `dmgplan: warning:` lines -- and, for an
#            infeasible problem (exit 1, found after work began), `dmgplan:` status lines
#   output:  true when a failing command still writes its output (a batch writes every good row)
#   why:     what the case is about
#
# Every case: no "Traceback" on stderr or stdout; an error leaves no {out} and no temporary file.
# Each case is a fresh interpreter (about 1 s of CPU), so the cases are marked slow: `pytest -m slow`
# (and .ci/run) runs them.
# The files are written by tests/corpus/make_corpus.py. DMGs are built at 20 mm / 20 deg (fast).

# ---------------------------------------------------------------------------------------- meshes
- id: stl-empty
  why: a zero-byte STL
  args: build {files}/empty.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: is empty
- id: stl-blank
  why: an STL of only whitespace
  args: build {files}/blank.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: is empty
- id: stl-garbage
  why: 600 random bytes named .stl
  args: build {files}/garbage.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: not a valid STL
- id: stl-truncated-binary
  why: a binary STL whose header announces 12 triangles but the file stops in the 4th
  args: build {files}/truncated.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: announces 12 triangles
- id: stl-zero-triangles
  why: a well-formed binary STL with 0 triangles
  args: build {files}/zero_triangles.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: no faces
- id: stl-ascii-nan
  why: an ASCII STL with a vertex coordinate 'nan'
  args: build {files}/ascii_nan.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: NaN
- id: stl-ascii-inf
  why: an ASCII STL with a vertex coordinate 'inf' (no numpy RuntimeWarning may leak)
  args: build {files}/ascii_inf.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: infinite
- id: stl-ascii-cut
  why: an ASCII STL cut in the middle of a facet
  args: build {files}/ascii_cut.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: ascii_cut.stl
- id: stl-ascii-crlf
  why: awkward but valid -- an ASCII STL with Windows line endings
  args: build {files}/ascii_crlf.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 0
- id: stl-metres-declared-mm
  why: a plate in metres loaded with --units mm (0.3 mm across)
  args: build {files}/plate_m.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: "--units: "
- id: stl-mm-declared-metres
  why: a plate in millimetres loaded with --units m (300 m across)
  args: build {files}/plate_mm.stl --units m --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: "--units: "
- id: stl-mm-no-unit
  why: a plate in millimetres without --units (300 units across)
  args: build {files}/plate_mm.stl --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: "--units: "
- id: stl-metres-no-unit
  why: awkward but valid -- a plate in metres without --units (a warning, metres assumed)
  args: build {files}/plate_m.stl --step 20 --angle-step 20 --out {out}
  exit: 0
  phrase: assuming metres
- id: stl-3km
  why: a 3 km plate in metres
  args: build {files}/plate_3km.stl --units m --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: 3000 m across
- id: stl-tiny
  why: a 3 mm plate in millimetres
  args: build {files}/tiny_plate.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: only 3 mm across
- id: stl-zero-thickness
  why: a degenerate plate of zero thickness (its top face alone)
  args: build {files}/flat.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: zero thickness
- id: stl-not-watertight
  why: awkward but valid -- a plate without its top face; the hole is filled and that is said
  args: build {files}/open_box.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 0
  phrase: filled
- id: stl-self-intersecting
  why: awkward but valid -- a plate and a bar through it (interpenetrating parts, union used)
  args: build {files}/interpenetrating.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 0
  phrase: separate parts
- id: stl-degenerate-faces
  why: awkward but valid -- a zero-area needle and a duplicate face are removed
  args: build {files}/degenerate_faces.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 0
  phrase: degenerate or duplicate
- id: stl-all-degenerate
  why: every triangle has zero area
  args: build {files}/all_degenerate.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: degenerate
- id: stl-inverted-winding
  why: awkward but valid -- every face wound inwards; re-oriented, and the DMG must be the plate's
  args: build {files}/inverted.stl --units mm --step 20 --angle-step 20 --out {out}
  exit: 0
  phrase: re-oriented
- id: obj-missing-material
  why: awkward but valid -- an OBJ whose mtllib does not exist
  args: build {files}/missing_material.obj --units mm --step 20 --angle-step 20 --out {out}
  exit: 0
- id: obj-no-faces
  why: an OBJ with vertices only
  args: build {files}/vertices_only.obj --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: no faces
- id: obj-bad-index
  why: an OBJ face naming vertex 99 of 8
  args: build {files}/bad_index.obj --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: bad_index.obj
- id: ply-no-faces
  why: a PLY with 4 vertices and 0 faces
  args: build {files}/no_faces.ply --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: no faces
- id: ply-truncated
  why: a PLY whose data stop in the middle of a vertex
  args: build {files}/truncated.ply --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: truncated.ply
- id: ply-garbage
  why: random bytes named .ply
  args: build {files}/garbage.ply --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: garbage.ply
- id: off-garbage
  why: an OFF header with too few numbers
  args: build {files}/garbage.off --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: garbage.off
- id: mesh-unknown-extension
  why: an ASCII STL named .xyz
  args: build {files}/plate.xyz --units mm --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: expected a tray config
- id: mesh-missing-file
  why: a mesh that does not exist
  args: build {files}/no_such_plate.stl --units mm --out {out}
  exit: 2
  phrase: no such file
- id: mesh-is-a-folder
  why: a folder given as the tray
  args: build {files} --units mm --out {out}
  exit: 2
  phrase: expected a tray config
- id: build-tiny-gripper
  why: infeasible -- a gripper that opens 2 mm cannot pinch a 5 mm plate
  args: build {files}/plate_mm.stl --units mm --gripper {files}/gripper_tiny.yaml --step 20 --angle-step 20 --out {out}
  exit: 1
  phrase: no pinch fits

# ---------------------------------------------------------------------------------------- build options and outputs
- id: build-step-zero
  args: build {files}/plate_mm.stl --units mm --step 0 --out {out}
  exit: 2
  phrase: --step must be a positive
- id: build-step-nan
  args: build {files}/plate_mm.stl --units mm --step nan --out {out}
  exit: 2
  phrase: --step must be a positive
- id: build-angle-step-7
  why: 7 degrees does not divide 360
  args: build {files}/plate_mm.stl --units mm --step 20 --angle-step 7 --out {out}
  exit: 2
  phrase: does not divide 360
- id: build-unknown-unit
  args: build {files}/plate_mm.stl --units furlong --out {out}
  exit: 2
  phrase: unknown unit
- id: build-scale-zero
  why: --scale 0 must not be silently read as 1
  args: build {files}/plate_mm.stl --units mm --scale 0 --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: scale must be a positive
- id: build-smooth-angle-negative
  args: build {files}/plate_mm.stl --units mm --smooth-angle -1 --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: smooth angle
- id: build-rotation-weight-nan
  args: build {files}/plate_mm.stl --units mm --rotation-weight nan --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: rotation weight
- id: build-out-folder-missing
  why: --out into a folder that does not exist
  args: build {files}/plate_mm.stl --units mm --step 20 --angle-step 20 --out {tmp}/no/such/dir/x.json
  exit: 2
  phrase: does not exist
- id: build-out-is-a-folder
  why: --out naming an existing folder
  args: build {files}/plate_mm.stl --units mm --step 20 --angle-step 20 --out {tmp}
  exit: 2
  phrase: is a folder
- id: build-unknown-option
  why: a usage error (click's own multi-line message, exit 2)
  args: build {files}/plate_mm.stl --units mm --stepp 20
  exit: 2
  phrase: no such option
  lines: many

# ---------------------------------------------------------------------------------------- tray configs (YAML)
- id: yaml-good
  why: the reference config of the corpus plate builds
  args: build {files}/good.yaml --out {out}
  exit: 0
- id: yaml-polygon-regions
  why: awkward but valid -- polygon regions, clockwise vertices, a quoted key '2'
  args: build {files}/polygon_regions.yaml --out {out}
  exit: 0
- id: yaml-wrong-type-mass
  args: build {files}/wrong_type_mass.yaml --out {out}
  exit: 2
  phrase: "key 'mass' must be a finite number > 0 kg, got 'heavy'"
- id: yaml-bool-mass
  args: build {files}/bool_mass.yaml --out {out}
  exit: 2
  phrase: "key 'mass'"
- id: yaml-nan-mass
  args: build {files}/nan_mass.yaml --out {out}
  exit: 2
  phrase: "key 'mass'"
- id: yaml-negative-mass
  args: build {files}/negative_mass.yaml --out {out}
  exit: 2
  phrase: "key 'mass' must be a finite number > 0 kg, got -"
- id: yaml-wrong-type-rect
  args: build {files}/wrong_type_rect.yaml --out {out}
  exit: 2
  phrase: regions.1.rect
- id: yaml-inverted-rect
  args: build {files}/inverted_rect.yaml --out {out}
  exit: 2
  phrase: xmin < xmax
- id: yaml-unknown-key
  args: build {files}/unknown_key.yaml --out {out}
  exit: 2
  phrase: unknown key 'massa'
- id: yaml-unknown-nested-key
  args: build {files}/unknown_nested_key.yaml --out {out}
  exit: 2
  phrase: unknown key 'limits.payload'
- id: yaml-missing-mesh-key
  args: build {files}/missing_mesh.yaml --out {out}
  exit: 2
  phrase: "key 'mesh'"
- id: yaml-mesh-not-found
  args: build {files}/mesh_not_found.yaml --out {out}
  exit: 2
  phrase: file not found
- id: yaml-bad-syntax
  args: build {files}/bad_syntax.yaml --out {out}
  exit: 2
  phrase: invalid YAML at line
- id: yaml-top-level-list
  args: build {files}/top_level_list.yaml --out {out}
  exit: 2
  phrase: expected a mapping
- id: yaml-empty
  args: build {files}/empty.yaml --out {out}
  exit: 2
  phrase: expected a mapping
- id: yaml-binary
  args: build {files}/binary.yaml --out {out}
  exit: 2
  phrase: not a text file
- id: yaml-bad-units
  args: build {files}/bad_units.yaml --out {out}
  exit: 2
  phrase: "key 'units'"
- id: yaml-zero-gravity
  args: build {files}/zero_gravity.yaml --out {out}
  exit: 2
  phrase: "key 'gravity'"
- id: yaml-force-and-payload
  args: build {files}/force_and_payload.yaml --out {out}
  exit: 2
  phrase: not both
- id: yaml-missing-region
  args: build {files}/missing_region.yaml --out {out}
  exit: 2
  phrase: regions.2
- id: yaml-start-short
  args: build {files}/start_short.yaml --out {out}
  exit: 2
  phrase: start.1
- id: yaml-no-such-gripper
  args: build {files}/no_such_gripper.yaml --out {out}
  exit: 2
  phrase: no such gripper
- id: yaml-bad-gripper-file
  args: build {files}/tray_bad_gripper.yaml --out {out}
  exit: 2
  phrase: "key 'max_opening'"
- id: yaml-gripper-file-as-tray
  why: a gripper YAML given where a tray config is expected
  args: build {files}/gripper_tiny.yaml --out {out}
  exit: 2
  phrase: unknown key 'max_opening'
- id: yaml-metres-as-mm
  why: a config saying mm for a mesh in metres
  args: build {files}/metres_as_mm.yaml --out {out}
  exit: 2
  phrase: "--units: "

# ---------------------------------------------------------------------------------------- DMG JSON
- id: dmg-good-info
  why: the hand-made two-component DMG
  args: info {files}/two_components.dmg.json
  exit: 0
- id: dmg-unknown-version
  args: info {files}/unknown_version.dmg.json
  exit: 2
  phrase: unknown schema 'dmgplan.dmg/2'
- id: dmg-wrong-kind
  why: a plan's schema name in a DMG file
  args: info {files}/wrong_kind.dmg.json
  exit: 2
  phrase: unknown schema
- id: dmg-no-schema
  args: info {files}/no_schema.dmg.json
  exit: 2
  phrase: no 'schema' key
- id: dmg-dangling-edge
  why: edited by hand -- an edge to node 99 of 20
  args: info {files}/dangling_edge.dmg.json
  exit: 2
  phrase: does not exist
- id: dmg-self-loop
  args: info {files}/self_loop.dmg.json
  exit: 2
  phrase: self-loop
- id: dmg-negative-length
  args: info {files}/negative_length.dmg.json
  exit: 2
  phrase: negative edge length
- id: dmg-negative-cost
  why: a negative cost would break Dijkstra's guarantees
  args: path --dmg {files}/negative_cost.dmg.json --from 0 --to 9
  exit: 2
  phrase: edge cost -1.0 must be >= 0
- id: dmg-nan-position
  args: info {files}/nan_position.dmg.json
  exit: 2
  phrase: non-finite position
- id: dmg-id-gap
  args: info {files}/id_gap.dmg.json
  exit: 2
  phrase: node ids
- id: dmg-string-arcs
  why: '"arcs": "all" (a string, not a list of [start, end])'
  args: info {files}/string_arcs.dmg.json
  exit: 2
  phrase: arcs
- id: dmg-short-position
  args: info {files}/short_position.dmg.json
  exit: 2
  phrase: malformed DMG
- id: dmg-no-nodes
  args: info {files}/no_nodes_key.dmg.json
  exit: 2
  phrase: malformed DMG
- id: dmg-zero-normal
  args: balance --dmg {files}/zero_normal.dmg.json --com 0.05 0.02 --out {out}
  exit: 2
  phrase: normal
- id: dmg-truncated
  args: info {files}/truncated.dmg.json
  exit: 2
  phrase: not valid JSON
- id: dmg-top-level-list
  args: info {files}/top_level_list.dmg.json
  exit: 2
  phrase: not a dmgplan DMG
- id: dmg-bom
  why: awkward but valid -- a DMG saved by an editor with a UTF-8 byte-order mark
  args: info {files}/bom.dmg.json
  exit: 0
- id: dmg-extra-keys
  why: awkward but valid -- unknown keys added by hand are ignored
  args: info {files}/extra_keys.dmg.json
  exit: 0
- id: dmg-empty-graph-info
  why: awkward but valid -- a DMG with no nodes can be summarised
  args: info {files}/empty_graph.dmg.json
  exit: 0
- id: dmg-empty-graph-balance
  why: infeasible -- no grasp at all
  args: balance --dmg {files}/empty_graph.dmg.json --com 0.05 0.02 --out {out}
  exit: 1
  phrase: no nodes

# ---------------------------------------------------------------------------------------- paths on a DMG
- id: path-null
  why: awkward but valid -- start = goal
  args: path --dmg {files}/two_components.dmg.json --from 3 --to 3 --out {out}
  exit: 0
- id: path-other-component
  why: infeasible -- the target is in another component
  args: path --dmg {files}/two_components.dmg.json --from 0 --to 19
  exit: 1
  phrase: component 1
- id: path-node-out-of-range
  args: path --dmg {files}/two_components.dmg.json --from 0 --to 99
  exit: 2
  phrase: out of range
- id: path-unknown-label
  args: path --dmg {files}/two_components.dmg.json --from 1:0 --to 3
  exit: 2
  phrase: no node with label
- id: path-blocked
  why: infeasible -- a blocking box over the whole left band
  args: path --dmg {files}/two_components.dmg.json --from 0 --to 9 --obstacle-box -0.12 0 0.01 0.1 0.2 0.05 --block
  exit: 1
  phrase: blocked by obstacles
- id: path-negative-box
  args: path --dmg {files}/two_components.dmg.json --from 0 --to 9 --obstacle-box 0 0 0 -1 1 1
  exit: 2
  phrase: box size must be positive
- id: path-blocked-edges
  why: awkward but valid -- node 2's edges have cost "inf" (blocked); the path from 1 to 3 goes around it
  args: path --dmg {files}/blocked_edges.dmg.json --from 1 --to 3 --out {out}
  exit: 0

# ---------------------------------------------------------------------------------------- balance: COM, mass, starts, regions, obstacles
- id: com-nan
  args: balance --com nan 0 --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: --com expects
- id: com-inf
  args: balance --com inf 0 --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: --com expects
- id: com-far-off-tray
  args: balance --com 5 5 --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: far outside the tray
- id: com-far-below
  args: balance --com 0.05 0.02 -10 --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: far outside the tray
- id: com-just-off-edge
  why: awkward but valid -- a COM 36 mm beyond the short edge (lever effect)
  args: balance --com 0.2 0.0 --mass 0.3 --step 20 --angle-step 20 --out {out}
  exit: 0
- id: com-mm
  why: awkward but valid -- the COM in millimetres
  args: balance --com-mm 50 20 --step 20 --angle-step 20 --out {out}
  exit: 0
- id: com-two-sources
  args: balance --com 0.05 0.02 --com-mm 50 20 --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: give exactly one of
- id: mass-negative
  args: balance --com 0.05 0.02 --mass -1 --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: ">= 0 kg"
- id: mass-nan
  args: balance --com 0.05 0.02 --mass nan --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: ">= 0 kg"
- id: start-node-out-of-range
  why: a start grasp that is not on the DMG (node id)
  args: balance --com 0.05 0.02 --start 9999 0 --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: out of range
- id: start-same-node
  why: both grippers at one grasp point
  args: balance --com 0.05 0.02 --start 0 0 --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: same
- id: start-off-the-dmg
  why: a tray config whose start grasp of gripper 2 is 1 m beyond the tray (not on the DMG)
  args: balance {files}/start_off_tray.yaml --com 0.01 0.0 --out {out}
  exit: 2
  phrase: start grasp of gripper 2
- id: region-off-tray
  why: infeasible -- region 1 misses the tray
  args: balance {files}/region_off_tray.yaml --com 0.01 0.0 --out {out}
  exit: 1
  phrase: no DMG node lies in it
- id: region-option-off-tray
  why: infeasible -- --region1 misses the tray
  args: balance --com 0.05 0.02 --region1 -0.9 -0.1 -0.8 0.1 --step 20 --angle-step 20 --out {out}
  exit: 1
  phrase: no DMG node lies in it
- id: region-option-inverted
  args: balance --com 0.05 0.02 --region1 0.1 0.1 0.0 0.0 --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: xmin < xmax
- id: regions-the-same
  why: awkward but valid -- both grippers share one region; the separation term keeps them apart
  args: balance {files}/same_region.yaml --com 0.01 0.0 --out {out}
  exit: 0
- id: target-other-component-tray
  why: infeasible -- the region of gripper 1 lies on the other plate (another DMG component)
  args: balance {files}/two_plates.yaml --com 0.01 0.0 --out {out}
  exit: 1
  phrase: outside component
- id: target-other-component-dmg
  why: infeasible -- --region1 over the other component of a hand-made DMG
  args: balance --dmg {files}/two_components.dmg.json --com 0.05 0.02 --region1 0.129 -0.1 0.164 0.1 --out {out}
  exit: 1
  phrase: outside component
- id: balance-two-components
  why: awkward but valid -- each gripper stays on its own component
  args: balance --dmg {files}/two_components.dmg.json --com 0.05 0.02 --out {out}
  exit: 0
- id: obstacle-whole-tray
  why: infeasible -- a box over the whole tray holds the grippers where they stand; no motion is collision-free
  args: balance --com 0.05 0.02 --object-box 0.014 0 0.05 0.5 0.4 0.09 --step 20 --angle-step 20 --out {out}
  exit: 1
  phrase: motion collides
- id: obstacle-whole-tray-blocked
  why: infeasible -- the same box with --block
  args: balance --com 0.05 0.02 --object-box 0.014 0 0.05 0.5 0.4 0.09 --block --step 20 --angle-step 20 --out {out}
  exit: 1
  phrase: blocked by obstacles
- id: balance-step-zero
  why: --step 0 must not be read as "the default"
  args: balance --com 0.05 0.02 --step 0 --out {out}
  exit: 2
  phrase: --step must be a positive
- id: balance-angle-step-zero
  args: balance --com 0.05 0.02 --step 20 --angle-step 0 --out {out}
  exit: 2
  phrase: --angle-step must be a positive
- id: balance-bad-mode
  args: balance --com 0.05 0.02 --mode weird --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: --mode must be one of
- id: balance-bad-solver
  args: balance --com 0.05 0.02 --solver weird --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: unknown solver
- id: balance-vmax-zero
  args: balance --com 0.05 0.02 --vmax 0 --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: vmax must be a positive
- id: balance-alpha-nan
  args: balance --com 0.05 0.02 --alpha nan --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: alpha
- id: balance-object-missing
  args: balance --com 0.05 0.02 --object {files}/no_such_mug.yaml --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: not found
- id: balance-out-is-a-folder
  args: balance --com 0.05 0.02 --step 20 --angle-step 20 --out {tmp}
  exit: 2
  phrase: is a folder

# ---------------------------------------------------------------------------------------- batches
- id: batch-bad-rows
  why: a COM file with text, NaN, a missing y, a far COM and a negative mass; the good rows are planned
  args: balance --com-file {files}/coms_bad_rows.csv --step 20 --angle-step 20 --out {tmp}/plans.jsonl
  exit: 2
  phrase: "row 2"
  lines: many
  output: true
- id: batch-bad-shard
  args: balance --com-file {files}/coms_good.csv --shard 3/2 --step 20 --angle-step 20 --out {tmp}/plans.jsonl
  exit: 2
  phrase: --shard K/N
- id: batch-not-a-com-file
  why: an F/T log given as a COM file
  args: balance --com-file {files}/ft_good.csv --step 20 --angle-step 20 --out {tmp}/plans.jsonl
  exit: 2
  phrase: x and y

# ---------------------------------------------------------------------------------------- force-torque logs
- id: ft-good
  args: estimate {files}/ft_good.csv --summary --out {out}
  exit: 0
- id: ft-awkward
  why: awkward but valid -- reversed column order, an extra column, comments, CRLF, a blank line
  args: estimate {files}/ft_awkward.csv --summary --out {out}
  exit: 0
- id: ft-one-sample
  why: awkward but valid -- a single sample
  args: estimate {files}/ft_one_sample.csv --summary --out {out}
  exit: 0
- id: ft-empty
  args: estimate {files}/ft_empty.csv --out {out}
  exit: 2
  phrase: empty file
- id: ft-header-only
  args: estimate {files}/ft_header_only.csv --out {out}
  exit: 2
  phrase: no data rows
- id: ft-missing-column
  args: estimate {files}/ft_missing_column.csv --out {out}
  exit: 2
  phrase: "column 'p2z': missing"
- id: ft-text-cell
  args: estimate {files}/ft_text_cell.csv --out {out}
  exit: 2
  phrase: "row 4, column 'f1z'"
- id: ft-nan-cell
  args: estimate {files}/ft_nan_cell.csv --out {out}
  exit: 2
  phrase: "row 5, column 'tau2x'"
- id: ft-empty-cell
  args: estimate {files}/ft_empty_cell.csv --out {out}
  exit: 2
  phrase: "row 3, column 'p1y'"
- id: ft-short-row
  args: estimate {files}/ft_short_row.csv --out {out}
  exit: 2
  phrase: "row 4, column 'f2x'"
- id: ft-time-backwards
  args: estimate {files}/ft_time_backwards.csv --out {out}
  exit: 2
  phrase: time goes backwards
- id: ft-duplicate-column
  args: estimate {files}/ft_duplicate_column.csv --out {out}
  exit: 2
  phrase: given twice
- id: ft-zero-normal
  args: estimate {files}/ft_zero_normal.csv --out {out}
  exit: 2
  phrase: normal nx, ny, nz is zero
- id: ft-semicolons
  why: a CSV with ';' separators
  args: estimate {files}/ft_semicolons.csv --out {out}
  exit: 2
  phrase: "column 't': missing"
- id: ft-tilted
  why: the tray tilted 80 degrees (f_com.n near zero)
  args: estimate {files}/ft_tilted.csv --out {out}
  exit: 2
  phrase: not horizontal enough
- id: ft-no-load
  args: estimate {files}/ft_no_load.csv --out {out}
  exit: 2
  phrase: no load measured
- id: ft-binary
  args: estimate {files}/ft_binary.csv --out {out}
  exit: 2
  phrase: not a text
- id: ft-missing-file
  args: estimate {files}/no_such_log.csv --out {out}
  exit: 2
  phrase: not found
- id: ft-balance-bad-log
  why: balance --ft-log with a bad row
  args: balance --ft-log {files}/ft_nan_cell.csv --step 20 --angle-step 20 --out {out}
  exit: 2
  phrase: "row 5, column 'tau2x'"
- id: ft-balance-good-log
  why: estimate, then plan with the estimate
  args: balance --ft-log {files}/ft_good.csv --step 20 --angle-step 20 --out {out}
  exit: 0

# ---------------------------------------------------------------------------------------- simulate
- id: sim-zero-samples
  args: simulate --com 0.04 -0.03 --mass 0.3 --samples 0 --out {out}
  exit: 2
  phrase: samples must be >= 1
- id: sim-rate-zero
  args: simulate --com 0.04 -0.03 --mass 0.3 --rate 0 --out {out}
  exit: 2
  phrase: rate must be a positive
- id: sim-negative-noise
  args: simulate --com 0.04 -0.03 --mass 0.3 --noise-force -1 --out {out}
  exit: 2
  phrase: force noise
- id: sim-negative-mass
  args: simulate --com 0.04 -0.03 --mass -1 --out {out}
  exit: 2
  phrase: mass
- id: sim-negative-seed
  args: simulate --com 0.04 -0.03 --mass 0.3 --seed -1 --out {out}
  exit: 2
  phrase: seed
- id: sim-same-grasps
  args: simulate --com 0.04 -0.03 --mass 0.3 --p1 0 0 0 --p2 0 0 0 --out {out}
  exit: 2
  phrase: coincide
- id: sim-good
  args: simulate --com 0.04 -0.03 --mass 0.3 --samples 20 --noise-force 0.05 --seed 1 --out {tmp}/log.csv
  exit: 0
