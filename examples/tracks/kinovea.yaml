# synthetic data made by undulate.tracks.synthetic from a simulated run; not a measurement
body: default
markers:
  - {name: m1, link: 1, at: centre}
  - {name: m2, link: 2, at: centre}
  - {name: m3, link: 3, at: centre}
  - {name: m4, link: 4, at: centre}
  - {name: m5, link: 5, at: centre}
scale: {metres_per_pixel: 0.0004}
substrate: cardboard
