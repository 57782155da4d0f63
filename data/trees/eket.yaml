# The IKEA EKET cabinet of the paper (section 4.1): a green leg first, then
# the two bars in either order, then the blue leg, then one of two tops.
name: eket
root:
  type: THEN
  name: eket_cabinet
  children:
    - {type: leaf, name: green_leg, behavior: PickAndPlace, object: green_leg}
    - type: AND
      name: bars
      children:
        - {type: leaf, name: pink_bar, behavior: PickAndPlace, object: pink_bar}
        - {type: leaf, name: yellow_bar, behavior: PickAndPlace, object: yellow_bar}
    - {type: leaf, name: blue_leg, behavior: PickAndPlace, object: blue_leg}
    - type: OR
      name: top
      children:
        - {type: leaf, name: purple_top, behavior: PickAndPlace, object: purple_top}
        - {type: leaf, name: orange_top, behavior: PickAndPlace, object: orange_top}
