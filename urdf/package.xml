<?xml version="1.0"?>
<package format="2">
  <name>grinding</name>
  <version>0.1.0</version>
  <description>The grinding arm, its tool and sensor frames.</description>
  <maintainer email="dev@grinding.invalid">grinding developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
