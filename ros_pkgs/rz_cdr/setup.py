from setuptools import setup

package_name = "rz_cdr"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="rz maintainers",
    maintainer_email="maintainers@rz.invalid",
    description="Plain CDR encoding and decoding of the rz graph's fixed-layout messages (stdlib only)",
    license="Apache-2.0",
)
