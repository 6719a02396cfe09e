# Six hand-made demonstrations in the spirit of Duvallet & Stentz (2010): in each scene the
# nearest-fire default would choose differently from an experienced incident commander.
# World coordinates in metres, y up; responders start near the station at the bottom edge.
version: 1
domain: firesim
worlds:
  cluster_and_isolated:
    version: 1
    size: [200, 200]
    buildings:
      - {id: lone, center: [100, 60], size: [10, 10]}
      - {id: c0, center: [130, 130], size: [10, 10]}
      - {id: c1, center: [143, 130], size: [10, 10]}
      - {id: c2, center: [156, 130], size: [10, 10]}
      - {id: c3, center: [130, 143], size: [10, 10]}
      - {id: c4, center: [143, 143], size: [10, 10]}
      - {id: c5, center: [156, 143], size: [10, 10]}
  shed_and_hall:
    version: 1
    size: [200, 200]
    buildings:
      - {id: shed, center: [90, 50], size: [6, 6]}
      - {id: hall, center: [140, 110], size: [20, 14]}
      - {id: house, center: [40, 150], size: [10, 10]}
  two_houses:
    version: 1
    size: [200, 200]
    buildings:
      - {id: near, center: [70, 50], size: [12, 10]}
      - {id: far, center: [150, 90], size: [12, 10]}
      - {id: barn, center: [30, 170], size: [14, 10]}
  small_and_big:
    version: 1
    size: [200, 200]
    buildings:
      - {id: hut, center: [80, 50], size: [6, 6]}
      - {id: depot, center: [150, 100], size: [20, 16]}
      - {id: house, center: [40, 160], size: [10, 10]}
  three_fires:
    version: 1
    size: [200, 200]
    buildings:
      - {id: lone, center: [100, 50], size: [10, 10]}
      - {id: w0, center: [30, 120], size: [10, 10]}
      - {id: w1, center: [43, 120], size: [10, 10]}
      - {id: w2, center: [30, 133], size: [10, 10]}
      - {id: w3, center: [43, 133], size: [10, 10]}
      - {id: e0, center: [157, 120], size: [10, 10]}
      - {id: e1, center: [170, 120], size: [10, 10]}
      - {id: e2, center: [157, 133], size: [10, 10]}
      - {id: e3, center: [170, 133], size: [10, 10]}
  spent_and_intact_blocks:
    version: 1
    size: [200, 200]
    buildings:
      - {id: s0, center: [60, 60], size: [10, 10]}
      - {id: s1, center: [73, 60], size: [10, 10]}
      - {id: s2, center: [60, 73], size: [10, 10]}
      - {id: s3, center: [73, 73], size: [10, 10]}
      - {id: i0, center: [140, 140], size: [10, 10]}
      - {id: i1, center: [153, 140], size: [10, 10]}
      - {id: i2, center: [140, 153], size: [10, 10]}
      - {id: i3, center: [153, 153], size: [10, 10]}
examples:
  - name: far-cluster-beats-near-isolated
    note: >-
      The isolated house has burned for a while and will be lost whatever happens next; the fresh
      fire at the corner of the block will take five more houses with it. Drive past the near fire.
    scene:
      world: cluster_and_isolated
      buildings: {lone: {burning: true, health: 0.7}, c0: {burning: true, health: 1.0}}
      agents: [[100, 20]]
    allocation: {a0: c0}
  - name: large-healthy-beats-small-nearly-gone
    note: The shed is almost gone and small; the hall is large and still nearly whole.
    scene:
      world: shed_and_hall
      buildings: {shed: {burning: true, health: 0.15}, hall: {burning: true, health: 0.9}}
      agents: [[100, 20]]
    allocation: {a0: hall}
  - name: fresh-fire-beats-spent-fire
    note: Two houses of one size; the near one has little left to save, the far one is just alight.
    scene:
      world: two_houses
      buildings: {near: {burning: true, health: 0.25}, far: {burning: true, health: 1.0}}
      agents: [[100, 20]]
    allocation: {a0: far}
  - name: big-beats-small
    note: Both fires are fresh; the depot holds ten times the hut's value.
    scene:
      world: small_and_big
      buildings: {hut: {burning: true, health: 1.0}, depot: {burning: true, health: 1.0}}
      agents: [[100, 15]]
    allocation: {a0: depot}
  - name: two-crews-for-the-blocks
    note: >-
      The lone house is nearest to both crews and well alight, but each fresh block fire threatens
      three more houses; send one crew to each block and let the lone house go.
    scene:
      world: three_fires
      buildings: {lone: {burning: true, health: 0.7}, w1: {burning: true, health: 1.0},
                  e0: {burning: true, health: 1.0}}
      agents: [[95, 15], [105, 15]]
    allocation: {a0: w1, a1: e0}
  - name: intact-block-beats-spent-block
    note: >-
      The near fire's neighbours are nearly burnt out already; the far fire stands among intact
      houses that are still worth saving.
    scene:
      world: spent_and_intact_blocks
      buildings: {s1: {burning: true, health: 1.0}, s0: {health: 0.15}, s2: {health: 0.15},
                  s3: {health: 0.15}, i0: {burning: true, health: 1.0}}
      agents: [[100, 20]]
    allocation: {a0: i0}
