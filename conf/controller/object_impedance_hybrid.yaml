# object_impedance with the relative motion across the normal held in position (a hybrid internal
# loop): the squeeze regulated along the normal, the end-effectors' relative position across it,
# the load's shares where the grasp puts them (MODEL §14).
defaults:
  - /schema/controller/object_impedance@_here_
  - _self_
name: object_impedance_hybrid
tangential: position
